"""The live window's recording (key ``r``): the drawn window frames go to DIR/gui_frames/ and
become DIR/<scene>_gui.mp4 (at ``run.fps``) when the window closes."""
from __future__ import annotations

import logging

log = logging.getLogger(__name__)


class Recording:
    """Start, stop and encode the recording of one window; ``say`` prints a status line."""

    def __init__(self, ctx, say):
        self.ctx = ctx
        self.say = say
        self.on = False
        self.frames = None

    def toggle(self) -> None:
        from tisph.output.video import FrameSequence

        self.on = not self.on
        if self.on and self.frames is None:
            self.frames = FrameSequence(self.ctx.out / "gui_frames")
        state = "on" if self.on else "off"
        self.say(f"recording {state} ({len(self.frames)} frames in {self.frames.directory})")

    def write(self, frame) -> None:
        if self.on:
            self.frames.write(frame)

    def finish(self) -> None:
        """Encode what was recorded (nothing when nothing was); a failed encoding is logged."""
        frames, self.frames = self.frames, None
        self.on = False
        if frames is None or len(frames) == 0:
            return
        from tisph.output.video import encode_mp4

        path = self.ctx.out / f"{self.ctx.scene.name}_gui.mp4"
        try:
            encode_mp4(frames, path, fps=self.ctx.params["run.fps"])
            self.say(f"recording: {len(frames)} frames -> {path}")
        except (OSError, RuntimeError, ValueError) as exc:
            log.error("could not encode the recording %s: %s", path, exc)

"""The cost table behind every run's time estimate: each scene at its defaults, each formulation.

    python benchmarks/bench_costs.py [--scenes kh,kh_3d,blob,square,contact,sod]
        [--out tisph/scenes/costs.json] [--merge]

For every scene and every formulation of ``tisph.numerics.formulations.COMPARE`` it runs
``python -m tisph.apps.<scene> --formulation F`` at the scene's defaults twice as a
subprocess: once with a fresh Taichi offline cache (``TISPH_CACHE_DIR``, kernels compile) and
once more on the same cache (they load).  From the runs' own ``summary.json`` it records

* ``particles`` and ``steps`` of each formulation, and the scene's ``n``, ``t_end``,
  ``resolution`` and ``output_dt``: what was run;
* ``us_per_particle_step``: the warm run's stepping time less ``tisph.scenes.size.STEP_OVERHEAD_S`` per
  step, per particle and step;
* ``frames`` and ``seconds_per_image``: what the frames cost (2D scenes);
* ``fixed_seconds``: the warm run's wall time less stepping and frames (initial state, the
  first passes, diagnostics, snapshots, the video);
* ``compile_seconds``: cold wall time less warm wall time (the kernels of one engine);
* ``wall_seconds_warm`` / ``wall_seconds_cold``: the two runs' own wall times.

A scene's further rows (``Scene.cost_rows``, e.g. ``kh_3d``: the KH slab) run the scene with the
row's settings to the row's own end time (the estimate scales steps and frames with t_end).  It
writes them with the machine's load average and core count to the table
(``tisph/scenes/costs.json``, which ``tisph.scenes.size.estimate`` reads).  Run it on an idle machine: the
table is what ``--dry-run`` and every run's opening line quote.  A full run takes about 15
minutes on 2 cores.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tisph.numerics.formulations import COMPARE  # noqa: E402
from tisph.scenes import SCENES  # noqa: E402
from tisph.scenes.size import COSTS_PATH, STEP_OVERHEAD_S  # noqa: E402  (the table and its model)


def table_rows() -> dict:
    """Every row of the table: name -> (scene, its settings, the end time or None for the default)."""
    from tisph.scenes import scene_declaration

    rows = {}
    for name in SCENES:
        rows[name] = (name, {}, None)
        for row, spec in scene_declaration(name).cost_rows.items():
            rows[row] = (name, spec["settings"], spec["t_end"])
    return rows


def row_arguments(settings: dict, t_end) -> list:
    """The command-line options of a row's settings and end time."""
    from tisph.params import set_arguments

    return set_arguments(settings) + (["--t-end", repr(t_end)] if t_end is not None else [])


def run_scene(scene: str, formulation: str, out: Path, cache: Path, extra=()) -> dict:
    """One default run of ``scene`` with ``formulation`` and the ``extra`` options; its summary.json."""
    env = dict(os.environ, TISPH_CACHE_DIR=str(cache))
    cmd = [sys.executable, "-m", f"tisph.apps.{scene}", "--formulation", formulation, "--quiet",
           "--out", str(out), *extra]
    done = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                          cwd=out.parent)
    if done.returncode:
        raise SystemExit(f"{' '.join(cmd[2:])} failed ({done.returncode}): {done.stderr.strip()[-2000:]}")
    return json.loads((out / "summary.json").read_text())


def entry(cold: dict, warm: dict) -> dict:
    """The table's entry of one scene and formulation from its cold and warm summaries."""
    run = next(iter(warm["runs"].values())) if "runs" in warm else warm
    steps = int(run["steps"])
    particles = int(warm["n_particles"])
    stepping = float(run["step_seconds"])
    render = warm.get("render") or {}
    frames = int(render.get("frames", 0))
    per_image = float(render.get("seconds_per_image", 0.0))
    return {
        "particles": particles, "steps": steps,
        "us_per_particle_step": (stepping / steps - STEP_OVERHEAD_S) / particles * 1e6,
        "frames": frames, "seconds_per_image": per_image,
        "fixed_seconds": float(warm["wall_seconds"]) - stepping - frames * per_image,
        "compile_seconds": max(0.0, float(cold["wall_seconds"]) - float(warm["wall_seconds"])),
        "wall_seconds_warm": float(warm["wall_seconds"]), "wall_seconds_cold": float(cold["wall_seconds"]),
    }


def scene_defaults(scene: str, settings=None, t_end=None) -> dict:
    """The run.* values of ``scene`` at its defaults with a row's ``settings`` (and the scene's
    derived defaults) that the estimate scales from."""
    from tisph.scenes import scene_declaration

    declaration = scene_declaration(scene)
    params = declaration.parameters()
    for key, value in (settings or {}).items():
        params.set(key, value)
    if declaration.derive:
        declaration.derive(params)
    return {"n": params["run.n"], "t_end": params["run.t_end"] if t_end is None else t_end,
            "resolution": params["run.resolution"], "output_dt": params["run.output_dt"]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    rows = table_rows()
    parser.add_argument("--scenes", default=",".join(rows), help=f"rows to measure, of {', '.join(rows)}")
    parser.add_argument("--out", default=str(COSTS_PATH))
    parser.add_argument("--merge", action="store_true",
                        help="keep the table's other scenes (re-measure some)")
    args = parser.parse_args(argv)
    table = {"machine": {"cores": os.cpu_count(), "load_before": os.getloadavg()[0]}, "scenes": {}}
    if args.merge and Path(args.out).is_file():
        table["scenes"] = json.loads(Path(args.out).read_text())["scenes"]
    with tempfile.TemporaryDirectory() as work:
        work = Path(work)
        for name in args.scenes.split(","):
            if name not in rows:
                parser.error(f"unknown row {name!r}: not one of {', '.join(rows)}")
            scene, settings, t_end = rows[name]
            extra = row_arguments(settings, t_end)
            row = dict(scene_defaults(scene, settings, t_end), formulations={})
            for formulation in COMPARE:
                cache = work / f"cache-{name}-{formulation}"
                cold = run_scene(scene, formulation, work / f"{name}-{formulation}-cold", cache, extra)
                warm = run_scene(scene, formulation, work / f"{name}-{formulation}-warm", cache, extra)
                row["formulations"][formulation] = entry(cold, warm)
                got = row["formulations"][formulation]
                print(f"{name} {formulation}: {got['particles']} particles, {got['steps']} steps, "
                      f"{got['us_per_particle_step']:.2f} us/particle-step, "
                      f"warm {got['wall_seconds_warm']:.1f} s, cold {got['wall_seconds_cold']:.1f} s",
                      flush=True)
            table["scenes"][name] = row
            table["machine"]["load_after"] = os.getloadavg()[0]
            Path(args.out).write_text(json.dumps(table, indent=1) + "\n")  # after each scene: nothing lost
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

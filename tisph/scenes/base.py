"""A scene's declaration and the parameters every scene shares.

A scene module (tisph/scenes/<name>.py) declares one :class:`Scene`: its initial state, its own
parameters and defaults, its diagnostics and frames (:mod:`tisph.scenes.outputs`) and the errors
of its summary; the registry in :mod:`tisph.scenes` names it.  :data:`SPH_PARAMETERS` and
:data:`RUN_PARAMETERS` are the one declaration of every common parameter (default, meaning,
range), from which ``--help``, config.toml and the checks are generated.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, replace
from typing import Callable, Optional

from tisph.numerics.formulations import FORMULATIONS
from tisph.numerics.kernels import KERNEL_NAMES
from tisph.params import Param, Parameters

log = logging.getLogger(__name__)

SPH_PARAMETERS = {
    "sph.formulation": Param("energy", "SPH formulation: " + ", ".join(FORMULATIONS) + " (docs/energy-form.md)"),
    "sph.kernel": Param("cubic", "smoothing kernel: " + ", ".join(KERNEL_NAMES)),
    "sph.eta": Param(1.2, "support radius H = 2 eta V^(1/d), V the particle volume (neighbours ~ (2 eta)^d)",
                     above=0.0),
    "sph.cfl": Param(0.3, "Courant factor of dt = cfl h / v_sig", above=0.0, at_most=1.0),
    "sph.acc_cfl": Param(0.3, "acceleration factor of dt = acc_cfl sqrt(h / |a|)", above=0.0),
    "sph.alpha": Param(1.0, "artificial viscosity alpha (Monaghan 1997), the ceiling with the switch", at_least=0.0),
    "sph.beta": Param(3.0, "signal-velocity beta of the viscosity and the time step", at_least=0.0),
    "sph.balsara": Param(False, "Balsara (1995) shear switch on the viscosity (2D and 3D)"),
    "sph.h_tol": Param(1e-3, "smoothing-length iteration tolerance max |H_new / H - 1|", above=0.0),
    "sph.h_max_iter": Param(30, "density passes per step before the h iteration counts as unconverged",
                           at_least=1),
    "sph.h_iterate_all": Param(False, "every h pass sums all particles, not only those whose H moved"),
    "sph.fixed_h": Param(False, "keep every support radius at its initial value"),
    "sph.guard": Param(True, "energy guards: a half kick lowers u by at most 1/sqrt(2), u above a floor"),
    "sph.cell_fraction": Param(1.0, "neighbour-grid cell width over the median support radius", above=0.0),
    "sph.conductivity": Param(0.0, "artificial conductivity alpha_u (Price 2008); 0 = off", at_least=0.0),
    "sph.conductivity_signal": Param("pressure", "the conductivity's signal speed: pressure, sqrt(|P_i - P_j| / "
                                                 "rho_ij) (Price 2008), or velocity, |v_ij . x_ij| / r_ij (Wadsley "
                                                 "et al. 2008), which mixes u in shear layers (docs/physics.md)"),
    "sph.alpha_switch": Param(False, "Morris & Monaghan (1997) per-particle alpha_i in [alpha_min, alpha]"),
    "sph.alpha_min": Param(0.1, "floor of the switch's alpha_i (at most sph.alpha)", at_least=0.0),
    "sph.alpha_decay": Param(0.1, "the switch's decay: alpha_i relaxes over h / (alpha_decay c)", above=0.0),
    "sph.h_continuous": Param(False, "symmetrised formulations: H_i >= H_j - r_ij for every neighbour"),
    "sph.gradient": Param("kernel", "gradient in the forces, viscosity and conductivity: kernel, or linear (integral "
                                    "approach, Garcia-Senz et al. 2012: its difference-form estimate is exact for "
                                    "linear fields; docs/physics.md)"),
    "sph.gradient_condition": Param(1e4, "with gradient = linear: a correction matrix with a larger condition "
                                         "number falls back to the kernel gradient (counted in guards)", at_least=1.0),
    "sph.reconstruct": Param("none", "viscosity and conductivity on values reconstructed linearly to each pair's "
                                     "midpoint with a van Leer limiter (none, linear; docs/physics.md)"),
    "sph.reconstruct_shock": Param(0.01, "with reconstruct = linear: the reconstruction fades out, and the plain "
                                         "viscosity acts, where a particle within a pair's supports compresses "
                                         "faster than this (-div v H / c, weighted by the compression's share of "
                                         "grad v; gone at twice it): shocks (docs/physics.md)", above=0.0),
    "sph.h_from": Param("formulation", "what H follows: the formulation's volume (formulation), the number "
                                       "density (number; symmetrised formulations) or the number density with "
                                       "phase weights, continuous across contacts (phase; the symmetrised "
                                       "formulations and energy; docs/energy-form.md)"),
    "sph.h_phase_max": Param(100.0, "with h_from = phase: the largest phase weight kappa_i (a particle counts "
                                    "1 / kappa_i in the number density that sets H, so a dense phase has up "
                                    "to kappa_i times the neighbours)", at_least=1.0),
}

#: Parameters that act only where another setting holds: key -> (that setting, in words; whether it
#: holds).  A value set for one of them where the setting does not hold is logged, not refused.
DEPENDENT_PARAMETERS = {
    "sph.conductivity_signal": ("sph.conductivity > 0", lambda p: p["sph.conductivity"] > 0),
    "sph.alpha_min": ("sph.alpha_switch = true", lambda p: p["sph.alpha_switch"]),
    "sph.alpha_decay": ("sph.alpha_switch = true", lambda p: p["sph.alpha_switch"]),
    "sph.h_phase_max": ("sph.h_from = phase", lambda p: p["sph.h_from"] == "phase"),
    "sph.reconstruct_shock": ("sph.reconstruct = linear", lambda p: p["sph.reconstruct"] == "linear"),
    "sph.gradient_condition": ("sph.gradient = linear or sph.reconstruct = linear",
                               lambda p: "linear" in (p["sph.gradient"], p["sph.reconstruct"])),
}


def warn_inactive(params: Parameters) -> None:
    """Log each dependent parameter given a value other than its default that has no effect
    because the setting it depends on does not hold (a config.toml or a snapshot repeats every
    default: those are not the user's settings)."""
    for key, (needs, holds) in DEPENDENT_PARAMETERS.items():
        if key in params and not params.is_default(key) and not holds(params):
            log.warning("%s = %s has no effect without %s", key, params[key], needs)


RUN_PARAMETERS = {
    "run.n": Param(100, "resolution: particles per unit length (--n)", at_least=1),
    "run.t_end": Param(1.0, "end time (--t-end)", at_least=0.0, restart_may_change=True),
    "run.max_steps": Param(0, "stop after this many steps; 0 = no limit (--max-steps)", at_least=0,
                           restart_may_change=True),
    "run.max_wall_seconds": Param(0.0, "stop this many seconds after the start; 0 = no limit (--max-wall)",
                                   at_least=0.0, restart_may_change=True),
    "run.output_dt": Param(0.1, "interval of outputs: diagnostics and frames", above=0.0,
                           restart_may_change=True),
    "run.frames": Param(True, "draw frames, video and plots (--no-frames: false)", restart_may_change=True),
    "run.fps": Param(24, "frames per second of the video", above=0, restart_may_change=True),
    "run.resolution": Param(512, "frame width in pixels", at_least=16, restart_may_change=True),
    "run.precision": Param("f64", "floating-point precision: f64 or f32 (--precision)"),
    "run.threads": Param(0, "CPU threads; 0 = all (--threads)", at_least=0, restart_may_change=True),
    "run.compare": Param(False, "run standard and energy SPH side by side (--compare)"),
    "run.progress_seconds": Param(2.0, "seconds between progress lines (0: every step)", at_least=0.0,
                                  restart_may_change=True),
    "run.max_projected_steps": Param(20_000_000, "stop as unstable when the time step would need more "
                                                 "steps than this to finish", at_least=1, restart_may_change=True),
    "run.snapshots": Param(True, "write restart snapshots (the final one at least)", restart_may_change=True),
    "run.snapshot_dt": Param(0.0, "interval of periodic snapshots; 0 = only the final one (--snapshot-dt)",
                              at_least=0.0, restart_may_change=True),
}


@dataclass
class Scene:
    """What a scene module declares; the runner does the rest.

    ``build(params) -> ParticleState``; ``evaluate(run, params) -> dict`` of named errors;
    ``diagnostics`` and ``frames`` declare what is recorded and drawn at every output time
    (tisph/scenes/outputs.py writes them); ``on_output(ctx)``, where given, is called after them at t = 0
    and at every output time for anything else;
    ``finish(ctx)`` after the last step (plots); ``prepare(state, params, config)``, where given,
    makes each formulation's own initial state from the built one (a relaxed start).  ``defaults`` holds the scene's own
    "scene.key" parameters and any overrides of the sph.* / run.* defaults.
    """

    name: str
    description: str
    dim: Callable
    defaults: dict
    build: Callable
    evaluate: Callable
    validate: Optional[Callable] = None
    on_output: Optional[Callable] = None
    finish: Optional[Callable] = None
    diagnostics: tuple = ()  # tisph.scenes.outputs.Diagnostic: figures recorded at every output time
    frames: Optional[object] = None  # tisph.scenes.outputs.Frames: what the frames show (None: no frames)
    add_arguments: Optional[Callable] = None
    prepare: Optional[Callable] = None  # prepare(state, params, config) -> the state one formulation starts from
    prepare_status: Optional[Callable] = None  # prepare_status(params) -> what prepare does, for the terminal ("" none)
    apply_arguments: Optional[Callable] = None
    gamma_key: str = ""
    outputs: tuple = ()  # files its finish writes beside the diagnostics' (tisph.output.outdir.scene_output_patterns)

    @property
    def has_frames(self) -> bool:
        return self.frames is not None

    def parameters(self) -> Parameters:
        merged = dict(SPH_PARAMETERS)
        merged.update(RUN_PARAMETERS)
        for key, value in self.defaults.items():
            # a scene's own key comes as a Param; a plain value overrides a common key's default
            # (keeping the common key's meaning and range: one declaration of each)
            merged[key] = value if isinstance(value, Param) or key not in merged else replace(merged[key], default=value)
        return Parameters(merged, sources={key: "scene" for key in self.defaults})


def run_formulations(params: Parameters) -> list:
    """The formulations a run steps: tisph.numerics.formulations.COMPARE with run.compare, else sph.formulation."""
    from tisph.numerics.formulations import COMPARE

    return list(COMPARE) if params["run.compare"] else [params["sph.formulation"]]

def validate_common(scene: Scene, params: Parameters) -> None:
    from tisph.numerics.formulations import formulation_class

    form_cls = formulation_class(params["sph.formulation"])  # ValueError naming an unknown or renamed one
    if params["sph.h_continuous"] and form_cls.uses_gradh:
        raise ValueError(f"sph.h_continuous applies to the symmetrised formulations (standard, energy-seed), "
                         f"not {params['sph.formulation']!r}")
    from tisph.numerics.simulation import CHOICES, unknown_choice

    for name in CHOICES:
        message = unknown_choice(name, params[f"sph.{name}"], prefix="sph.")
        if message:
            raise ValueError(message)
    for name in run_formulations(params):
        if not formulation_class(name).accepts_h_from(params["sph.h_from"]):
            raise ValueError(f"sph.h_from {params['sph.h_from']!r} applies to the symmetrised formulations "
                             f"(standard, energy-seed){' and energy' if params['sph.h_from'] == 'phase' else ''}, "
                             f"not {name!r}")
    if params["sph.kernel"] not in KERNEL_NAMES:
        raise ValueError(f"unknown kernel {params['sph.kernel']!r} (choose from {', '.join(KERNEL_NAMES)})")
    if params["run.n"] <= 0:
        raise ValueError(f"--n must be a positive integer, got {params['run.n']}")
    t_end = params["run.t_end"]
    if not math.isfinite(t_end) or t_end < 0:
        raise ValueError(f"--t-end must be a finite number >= 0, got {t_end}")
    if params["run.max_steps"] < 0:
        raise ValueError(f"--max-steps must be >= 0, got {params['run.max_steps']}")
    wall = params["run.max_wall_seconds"]
    if not math.isfinite(wall) or wall < 0:
        raise ValueError(f"--max-wall must be a finite number of seconds >= 0, got {wall}")
    snapshot_dt = params["run.snapshot_dt"]
    if not math.isfinite(snapshot_dt) or snapshot_dt < 0:
        raise ValueError(f"--snapshot-dt must be a finite number >= 0, got {snapshot_dt}")
    if params["run.threads"] < 0:
        raise ValueError(f"--threads must be >= 0, got {params['run.threads']}")
    if params["run.precision"] not in ("f64", "f32"):
        raise ValueError(f"unknown precision {params['run.precision']!r} (choose from f64, f32)")
    if scene.gamma_key and params[scene.gamma_key] <= 1.0:
        raise ValueError(f"gamma must be > 1, got {params[scene.gamma_key]}")
    params.check()  # the declared ranges (SPH_PARAMETERS, RUN_PARAMETERS, the scenes' own)

"""Stability suite: stiff and extreme cases for every formulation (Sedov 1959; Toro 2009, ch. 4).

    python -m tisph.tools.stability [--out DIR] [--quick] [--cases LIST] [--formulations LIST]
        [--wall-limit S] [--quiet]

Cases (1D tubes in the periodic box [0, 2) of tisph.ics.tube, interface at x = 1; errors over
a window around it, volume-weighted L1 as in the sod scene):

* ``sedov``: 2D Sedov-Taylor blast, unit periodic box, rho = 1, E = 1 shared by the four
  particles nearest the centre, background u 1e-7 of theirs (pressure ratio 1e7), gamma 5/3;
  error: L1 of rho against tisph.analysis.sedov within 1.5 shock radii, t = 0.05 (R = 0.26).
* ``strong_tube``: Toro's test 3 (rho, v, P) = (1, 0, 1000) | (1, 0, 0.01), pressure ratio 1e5,
  gamma 1.4, t = 0.012; L1 of rho over [0.5, 1.5] against the exact Riemann solution.
* ``contact100``, ``contact1000``: a contact at density ratio 100 and 1000 (P = 1, v = 0,
  gamma 5/3), the dense side on a lattice of ratio x the light side's particles per length
  (16 and 4 light particles per unit length, t = 0.5 and 0.05); max |P/P0 - 1| and max |v| / c
  (exact: the initial state).
* ``cold_shear``: 2D shear layer at Mach 10: rho = 1, vx = +-1/2 (the stripe |y - 1/2| < 1/4
  against the rest), P such that |dv| / c = 10, alpha 1 with the Balsara switch; a vortex sheet
  at relative Mach > 2 sqrt(2) is stable, so the exact solution is the initial state: rms vy / |dv|
  and the mean |rho - 1| at t = 1.
* ``toro123``: Toro's "123" problem (1, -2, 0.4) | (1, 2, 0.4), gamma 1.4, t = 0.15: two
  rarefactions leave near-vacuum (p* = 0.0019) between them; L1 of rho over [0.65, 1.35].
* ``gamma1.01``: Sod's tube with gamma = 1.01, t = 0.2; L1 of rho over [0.5, 1.5].
* ``cfl0.8``: Sod's tube (gamma 1.4) with the time-step factors cfl = acc_cfl = 0.8.
* ``contact4``, ``kh_sharp``: scenes of ``tisph.scenes`` (the 1:4 contact; KH with step interfaces,
  n = 32, t = 1.5) with their own numerics and errors: a :class:`Case` names a scene and its
  ``--set`` overrides, so any scene can join the suite.
* ``stripe10``, ``stripe100``, ``stripe1000``: 2D contacts at rest (tisph.ics.drop): the stripe
  |y - 1/2| < 1/4 of density 10, 100 and 1000 (material 1) in gas of density 1 (material 0), two
  ideal gases of gamma 5/3 at P = 1, one cubic lattice of 32 x 32 for both (equal volumes, masses
  in the density ratio), t = 1; max |P/P0 - 1| and max |v| / c0 (c0 of each particle's material).
* ``water_stripe``: the same stripe of water (a stiffened gas, gamma 4.4, p_inf 6e8 Pa, 1000
  kg/m^3) in air (gamma 1.4, 1 kg/m^3) at 1e9 Pa, SI units, for 10 sound crossings of the water's
  width (1.9e-3 s); the errors of the stripes.

A run stops cleanly where the engine says it must (tisph.numerics.integrator.InstabilityError,
tisph.numerics.neighbours.GridError), when its time step collapses so far that finishing would take more
than the step limit (checked over 100 steps), or at the wall-clock limit: every case runs through
the scenes' run loop, :class:`tisph.run.Runner`;
a formulation that does not take a case (``energy-seed`` has no stiffened gas) is recorded as
"refused" with the engine's reason; any other exception is recorded as "crashed" with its
message.  A failure is a finding: the suite records it and goes on.  Each row reports the
result, the time reached, steps, the smallest dt, momentum and energy drift
(Simulation.conservation), guard activations (kick_limit, u_floor, steps with unconverged
smoothing lengths) and the error where an exact solution exists.
Writes DIR/stability.md and DIR/stability.csv; ``--quick`` runs tiny resolutions for the tests.
"""
from __future__ import annotations

import argparse
import logging
import math
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from tisph.analysis.riemann import RiemannState, exact_profile
from tisph.ics.lattice import cubic_lattice
from tisph.ics.tube import INTERFACE, two_state_tube
from tisph.numerics.state import ParticleState, support_radius
from tisph.output.atomic import atomic_write_csv, atomic_write_text
from tisph.tools import variants

log = logging.getLogger(__name__)

ETA = 1.2


@dataclass
class Setup:
    """One case at one resolution: initial state, engine settings, end time and error figures."""

    state: ParticleState
    config: dict
    t_end: float
    error: Optional[Callable] = None
    resolution: str = ""


@dataclass(frozen=True)
class Case:
    """A case built here (``build(quick) -> Setup``), or a scene of tisph.scenes run with the
    ``--set`` overrides ``sets`` (and ``quick_sets`` under --quick): any scene can join."""

    name: str
    description: str
    build: Optional[Callable] = None
    scene: str = ""
    sets: tuple = ()
    quick_sets: tuple = ()


# -- error figures ---------------------------------------------------------------------------

def _tube_l1(left: RiemannState, right: RiemannState, gamma: float, window) -> Callable:
    def error(sim) -> dict:
        state = sim.state()
        d = sim.derived()
        x = state.x[:, 0]
        rho_exact, _, _ = exact_profile(x, sim.time, INTERFACE, left, right, gamma)
        sel = (x >= window[0]) & (x <= window[1])
        vol = (state.m / d["rho"])[sel]
        return {"L1_rho": float(np.sum(vol * np.abs(d["rho"][sel] - rho_exact[sel])) / np.sum(vol))}

    return error


def _contact_errors(p0: float, gamma: float) -> Callable:
    def error(sim) -> dict:
        state = sim.state()
        d = sim.derived()
        c = np.sqrt(gamma * (gamma - 1.0) * state.u)
        return {"max_dP": float(np.max(np.abs(d["P"] / p0 - 1.0))),
                "max_v_over_c": float(np.max(np.abs(state.v[:, 0]) / c))}

    return error


# -- cases -----------------------------------------------------------------------------------

def _tube(n, left, right, gamma, t_end, window, **config) -> Setup:
    state = two_state_tube(n, rho_left=left.rho, p_left=left.P, v_left=left.v, rho_right=right.rho,
                           p_right=right.P, v_right=right.v, gamma=gamma, eta=ETA)
    return Setup(state, dict(gamma=gamma, **config), t_end, _tube_l1(left, right, gamma, window), f"n = {n}")


def sedov_setup(quick: bool, n: Optional[int] = None, pressure_ratio: float = 1e7,
                gamma: float = 5.0 / 3.0, energy: float = 1.0) -> Setup:
    """Equal-mass square lattice, E shared by the four particles nearest the centre."""
    from tisph.analysis.sedov import sedov_profile, shock_radius

    n = n or (12 if quick else 64)
    t_end = 0.005 if quick else 0.05
    x = cubic_lattice([n, n], 0.0, 1.0)
    m = np.full(len(x), 1.0 / n ** 2)
    r = np.linalg.norm(x - 0.5, axis=1)
    hot = np.argsort(r, kind="stable")[:4]
    u_hot = energy / (4 * m[0])
    u = np.full(len(x), u_hot / pressure_ratio)
    u[hot] = u_hot
    state = ParticleState(x=x, v=np.zeros_like(x), m=m, u=u, h=support_radius(m, ETA, 2), box=np.ones(2))

    def error(sim) -> dict:
        s = sim.state()
        d = sim.derived()
        dx = s.x - 0.5
        dx -= np.round(dx)
        radius = np.linalg.norm(dx, axis=1)
        R = shock_radius(sim.time, energy, 1.0, gamma, 2)
        rho_exact, _, _ = sedov_profile(radius, sim.time, energy, 1.0, gamma, 2)
        sel = radius < 1.5 * R
        vol = (s.m / d["rho"])[sel]
        return {"L1_rho": float(np.sum(vol * np.abs(d["rho"][sel] - rho_exact[sel])) / np.sum(vol)),
                "peak_rho_over_exact": float(d["rho"].max() / ((gamma + 1) / (gamma - 1)))}

    return Setup(state, dict(gamma=gamma), t_end, error, f"{n}x{n}")


def strong_tube_setup(quick: bool) -> Setup:
    return _tube(40 if quick else 200, RiemannState(1.0, 0.0, 1000.0), RiemannState(1.0, 0.0, 0.01), 1.4,
                 0.003 if quick else 0.012, (0.5, 1.5))


def contact_setup(ratio: float, quick: bool) -> Setup:
    # light-side particles per unit length and end time, (quick, default); at ratio 1000 every
    # dense particle within a light support radius of the interface visits ~ratio x more
    # candidates, so the 1000 case is kept short
    light = {100.0: (8, 16), 1000.0: (3, 4)}[ratio][0 if quick else 1]
    t_end = {100.0: (0.02, 0.5), 1000.0: (0.003, 0.05)}[ratio][0 if quick else 1]
    gamma, p0 = 5.0 / 3.0, 1.0
    n = int(ratio * light)
    state = two_state_tube(n, rho_left=ratio, p_left=p0, v_left=0.0, rho_right=1.0, p_right=p0,
                           v_right=0.0, gamma=gamma, eta=ETA)
    return Setup(state, dict(gamma=gamma), t_end, _contact_errors(p0, gamma),
                 f"{n} + {light} per unit length")


def cold_shear_setup(quick: bool, mach: float = 10.0) -> Setup:
    n = 8 if quick else 32
    t_end = 0.05 if quick else 1.0
    gamma = 5.0 / 3.0
    dv = 1.0
    c = dv / mach
    pressure = c * c / gamma  # rho = 1
    x = cubic_lattice([n, n], 0.0, 1.0)
    stripe = np.abs(x[:, 1] - 0.5) < 0.25
    v = np.zeros_like(x)
    v[:, 0] = np.where(stripe, 0.5 * dv, -0.5 * dv)
    m = np.full(len(x), 1.0 / n ** 2)
    state = ParticleState(x=x, v=v, m=m, u=np.full(len(x), pressure / (gamma - 1.0)),
                          h=support_radius(m, ETA, 2), box=np.ones(2))

    def error(sim) -> dict:
        s = sim.state()
        d = sim.derived()
        return {"vy_rms_over_dv": float(np.sqrt(np.mean(s.v[:, 1] ** 2)) / dv),
                "rho_l1": float(np.mean(np.abs(d["rho"] - 1.0)))}

    return Setup(state, dict(gamma=gamma, balsara=True), t_end, error, f"{n}x{n}, Mach {mach:g}")


def toro123_setup(quick: bool) -> Setup:
    return _tube(40 if quick else 200, RiemannState(1.0, -2.0, 0.4), RiemannState(1.0, 2.0, 0.4), 1.4,
                 0.02 if quick else 0.15, (0.65, 1.35))


def sod_setup(quick: bool, gamma: float, **config) -> Setup:
    return _tube(40 if quick else 200, RiemannState(1.0, 0.0, 1.0), RiemannState(0.125, 0.0, 0.1), gamma,
                 0.02 if quick else 0.2, (0.5, 1.5), **config)


def _rest_errors(p0: float, sound_speeds: np.ndarray) -> Callable:
    """max |P/P0 - 1| and max |v| / c0 of a state at rest, c0 each particle's material's sound speed
    in the initial state (``sound_speeds`` by material id)."""
    def error(sim) -> dict:
        state = sim.state()
        c0 = sound_speeds[state.material]
        return {"max_dP": float(np.max(np.abs(sim.derived()["P"] / p0 - 1.0))),
                "max_v_over_c": float(np.max(np.linalg.norm(state.v, axis=1) / c0))}

    return error


def stripe_setup(quick: bool, ratio: float = 0.0) -> Setup:
    """The 2D contact at rest of tisph.ics.drop: the stripe |y - 1/2| < 1/4 of density ``ratio``
    in gas of density 1, two ideal gases of gamma 5/3 at P = 1 (``ratio`` 0: water, a stiffened
    gas of gamma 4.4 and p_inf 6e8 Pa at 1000 kg/m^3, in air, gamma 1.4 at 1 kg/m^3, at 1e9 Pa,
    SI units, t = 10 sound crossings of the water's width); one lattice of n per unit length."""
    from tisph.ics.drop import region_initial_state
    from tisph.numerics.eos import IdealGas
    from tisph.scenes import water_drop

    n = 8 if quick else 32
    if ratio:
        materials, rho, p0 = (IdealGas(5.0 / 3.0), IdealGas(5.0 / 3.0)), (1.0, ratio), 1.0
    else:
        materials, rho = (water_drop.AIR, water_drop.WATER), (water_drop.RHO_AIR, water_drop.RHO_WATER)
        p0 = water_drop.DEFAULT_PRESSURE
    c0 = np.array([float(eos.sound_speed(r, eos.internal_energy(r, p0))) for eos, r in zip(materials, rho)])
    if ratio:
        t_end = 0.02 if quick else 1.0
    else:  # ten sound crossings of the water's width, 1/2
        t_end = 1.0e-5 if quick else 10 * 0.5 / c0[1]
    state = region_initial_state(n, materials=materials, rho_outer=rho[0], rho_inner=rho[1], pressure=p0,
                                 shape="stripe", eta=ETA)
    return Setup(state, dict(gamma=materials[0].gamma, balsara=True, materials=materials), t_end,
                 _rest_errors(p0, c0), f"{n}x{n}")


CASES = (Case("sedov", "2D Sedov-Taylor blast, pressure ratio 1e7", sedov_setup),
         Case("strong_tube", "shock tube, pressure ratio 1e5 (Toro test 3)", strong_tube_setup),
         Case("contact100", "contact at density ratio 100", lambda quick: contact_setup(100.0, quick)),
         Case("contact1000", "contact at density ratio 1000", lambda quick: contact_setup(1000.0, quick)),
         Case("cold_shear", "2D cold shear layer at Mach 10", cold_shear_setup),
         Case("toro123", "Toro's 123 problem (near vacuum)", toro123_setup),
         Case("gamma1.01", "Sod shock tube with gamma = 1.01", lambda quick: sod_setup(quick, 1.01)),
         Case("cfl0.8", "Sod shock tube at cfl = acc_cfl = 0.8",
              lambda quick: sod_setup(quick, 1.4, cfl=0.8, acc_cfl=0.8)),
         Case("contact4", "the contact scene: 1:4 density jump, n = 400, t = 1", scene="contact",
              quick_sets=("run.n=64", "run.t_end=0.2")),
         Case("kh_sharp", "the KH scene with step interfaces, n = 32, t = 1.5", scene="kh",
              sets=("kh.variant=sharp", "run.n=32", "run.t_end=1.5"), quick_sets=("run.n=10",)),
         *(Case(f"stripe{ratio}", f"2D contact at rest, density ratio {ratio} (the stripe)",
                lambda quick, ratio=ratio: stripe_setup(quick, float(ratio))) for ratio in (10, 100, 1000)),
         Case("water_stripe", "2D water-air contact at rest at 1e9 Pa, density ratio 1000", stripe_setup))


# -- running a case ----------------------------------------------------------------------------

class Refused(Exception):
    """A formulation that does not take a case's set-up (an equation of state it has no form
    for): the engine's one-line reason, recorded as the case's result."""


@dataclass
class CaseResult:
    case: str
    formulation: str
    resolution: str = ""
    n_particles: int = 0
    result: str = "finished"
    t_end: float = math.nan
    t_reached: float = 0.0
    steps: int = 0
    min_dt: float = math.nan
    momentum_drift: float = math.nan
    energy_drift: float = math.nan
    guards: dict = field(default_factory=dict)
    h_unconverged_steps: int = 0
    passes_per_step: float = math.nan
    errors: dict = field(default_factory=dict)
    wall_seconds: float = 0.0

    @property
    def finished(self) -> bool:
        return self.result == "finished"


def _finite_state(sim) -> bool:
    a = sim.store.arrays(("x", "v", "u"))
    return all(np.all(np.isfinite(v)) for v in a.values())


def _engine_run(case: Case, formulation: str, quick: bool, limits: dict, out: "CaseResult"):
    """(runner, evaluate) of a case built here: its Setup on the suite's cubic kernel, eta 1.2."""
    from tisph.numerics.simulation import SimConfig, Simulation
    from tisph.run import Run, Runner

    setup = case.build(quick)
    out.resolution, out.n_particles, out.t_end = setup.resolution, setup.state.n, setup.t_end
    config = SimConfig(formulation=variants.base(formulation), kernel="cubic", eta=ETA,
                       **dict(setup.config, **variants.config_overrides(formulation)))
    try:
        config.validate()
    except ValueError as exc:
        raise Refused(str(exc)) from None
    sim = Simulation(setup.state, config)
    runner = Runner([Run(formulation, sim)], t_end=setup.t_end, output_dt=setup.t_end, watch_signals=False,
                    **limits)
    return runner, (lambda: setup.error(sim) if setup.error is not None else {})


def _scene_run(case: Case, formulation: str, quick: bool, limits: dict, out: "CaseResult", scratch: Path):
    """(runner, evaluate) of a case that is a scene of tisph.scenes with parameter overrides: the
    scene's own numerics, initial state, diagnostics and errors, through the scene runner
    (:func:`tisph.scenes.runs.make_runner`)."""
    from tisph.scenes import scene_declaration
    from tisph.scenes.base import scene_parameters
    from tisph.scenes.runs import RunContext, make_runner, new_runs

    scene = scene_declaration(case.scene)
    options = {"sph.formulation": variants.base(formulation), **variants.overrides(formulation),
               "run.frames": False, "run.snapshots": False}
    params, _ = scene_parameters(scene, sets=case.sets + (case.quick_sets if quick else ()),
                                 options={key: (value, "stability") for key, value in options.items()})
    runs = new_runs(scene, params)
    out.resolution, out.n_particles, out.t_end = f"n = {params['run.n']}", runs[0].sim.n, params["run.t_end"]
    ctx = RunContext(scene, params, scratch, runs)
    runner = make_runner(ctx, watch_signals=False)
    for key, value in limits.items():
        setattr(runner, key, value)
    runner.deadline = runner.wall_start + runner.max_wall_seconds
    return runner, (lambda: scene.evaluate(runs[0], params))


def run_case(case: Case, formulation: str, quick: bool, wall_limit: float, step_limit: int) -> CaseResult:
    """Run one case for one formulation; every way it can end is a row, never an exception."""
    import tempfile

    from tisph.numerics.integrator import InstabilityError
    from tisph.numerics.neighbours import GridError

    out = CaseResult(case.name, formulation)
    t0 = time.perf_counter()
    limits = dict(max_steps=step_limit, max_wall_seconds=wall_limit, max_projected_steps=step_limit,
                  wall_start=t0)
    sim = None
    evaluate = None
    with tempfile.TemporaryDirectory(prefix="tisph-stability-") as scratch:
        try:
            if case.scene:
                runner, evaluate = _scene_run(case, formulation, quick, limits, out, Path(scratch))
            else:
                runner, evaluate = _engine_run(case, formulation, quick, limits, out)
            sim = runner.runs[0].sim
            outcome = runner.run()
            if outcome == "interrupted":
                raise KeyboardInterrupt
            if outcome == "unstable":
                out.result = f"stopped: {runner.error}"
            elif outcome == "limit":
                out.result = (f"stopped: step limit {step_limit} at t = {sim.time:.4g}"
                              if sim.stats.steps >= step_limit
                              else f"stopped: wall-clock limit {wall_limit:g} s at t = {sim.time:.4g}")
        except (InstabilityError, GridError) as exc:  # the initial passes
            out.result = f"stopped: {exc}"
        except Refused as exc:
            out.result = f"refused: {exc}"
        except KeyboardInterrupt:
            raise
        except Exception as exc:  # noqa: BLE001 - an unexpected failure is a finding, recorded with its message
            log.debug("case %s (%s) crashed:\n%s", case.name, formulation, traceback.format_exc())
            out.result = f"crashed: {type(exc).__name__}: {exc}"
        out.wall_seconds = time.perf_counter() - t0
        if sim is not None:
            out.t_reached = sim.time
            out.steps = sim.stats.steps
            out.min_dt = sim.stats.min_dt if sim.stats.steps else math.nan
            out.guards = dict(sim.stats.guards)
            out.h_unconverged_steps = sim.stats.h_unconverged_steps
            out.passes_per_step = sim.stats.density_passes / (sim.stats.steps + 1)
            try:
                if sim.initial_totals is not None:
                    cons = sim.conservation()
                    out.momentum_drift, out.energy_drift = cons["momentum"], cons["energy"]
                if out.finished and not _finite_state(sim):
                    out.result = "stopped: non-finite state at the end"
                if out.finished:
                    out.errors = evaluate()
            except Exception as exc:  # noqa: BLE001 - a broken state may not be evaluable
                out.errors = {}
                log.warning("case %s (%s): could not evaluate: %s", case.name, formulation, exc)
            sim.close()
    return out


# -- output ------------------------------------------------------------------------------------

CSV_FIELDS = ("case", "formulation", "resolution", "n_particles", "result", "t_end", "t_reached", "steps",
              "min_dt", "momentum_drift", "energy_drift", "kick_limit", "u_floor", "h_unconverged_steps",
              "density_passes_per_step", "errors", "wall_seconds")


def result_row(r: CaseResult) -> dict:
    return {"case": r.case, "formulation": r.formulation, "resolution": r.resolution,
            "n_particles": r.n_particles, "result": r.result, "t_end": r.t_end, "t_reached": r.t_reached,
            "steps": r.steps, "min_dt": r.min_dt, "momentum_drift": r.momentum_drift,
            "energy_drift": r.energy_drift, "kick_limit": r.guards.get("kick_limit", 0),
            "u_floor": r.guards.get("u_floor", 0), "h_unconverged_steps": r.h_unconverged_steps,
            "density_passes_per_step": r.passes_per_step,
            "errors": ";".join(f"{k}={v:.6g}" for k, v in r.errors.items()), "wall_seconds": r.wall_seconds}


def _g(value, spec=".2e") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, spec)


def write_outputs(out: Path, results: list, quick: bool) -> None:
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_csv(out / "stability.csv", CSV_FIELDS,
                     ({k: ("" if isinstance(v, float) and not math.isfinite(v) else v)
                       for k, v in result_row(r).items()} for r in results))
    lines = ["# Stability suite", "", f"Resolutions: {'quick (tiny)' if quick else 'default'}.  Guards: "
             "kick = kick_limit activations (u may fall by at most half a step), floor = u_floor "
             "activations, h = steps whose smoothing lengths did not converge; passes = density "
             "passes (smoothing-length iterations) per step.", ""]
    for case in CASES:
        mine = [r for r in results if r.case == case.name]
        if not mine:
            continue
        lines += [f"## {case.name}: {case.description}", "", f"Resolution: {mine[0].resolution} "
                  f"({mine[0].n_particles} particles), t_end = {mine[0].t_end:g}.", "",
                  "| formulation | result | t reached | steps | min dt | momentum drift | energy drift "
                  "| guards kick / floor / h | passes | error | wall s |",
                  "|---|---|---:|---:|---:|---:|---:|---|---:|---|---:|"]
        for r in mine:
            errors = ", ".join(f"{k} = {v:.3g}" for k, v in r.errors.items()) or "-"
            guards = (f"{r.guards.get('kick_limit', 0)} / {r.guards.get('u_floor', 0)} / "
                      f"{r.h_unconverged_steps}")
            result = r.result.replace("|", "/")
            lines.append(f"| {r.formulation} | {result} | {r.t_reached:.4g} | {r.steps} | {_g(r.min_dt)} "
                         f"| {_g(r.momentum_drift)} | {_g(r.energy_drift)} | {guards} "
                         f"| {_g(r.passes_per_step, '.1f')} | {errors} | {r.wall_seconds:.1f} |")
        lines.append("")
    atomic_write_text(out / "stability.md", "\n".join(lines) + "\n")


def run_suite(cases: list, formulations: list, quick: bool, wall_limit: float, step_limit: int,
              out: Optional[Path] = None, quiet: bool = False) -> list:
    """Every case for every formulation, in order; writes the outputs when ``out`` is given."""
    from tisph import backend

    if backend.active() is None:
        backend.init()
    results = []
    total = len(cases) * len(formulations)
    start = time.perf_counter()
    for case in cases:
        for f in formulations:
            r = run_case(case, f, quick, wall_limit, step_limit)
            results.append(r)
            if not quiet:
                errors = ", ".join(f"{k} = {v:.3g}" for k, v in r.errors.items())
                print(f"[{len(results):2d}/{total}] {case.name:12s} {f:15s} {r.result[:90]}  "
                      f"({r.steps} steps, {r.wall_seconds:.1f} s{', ' + errors if errors else ''}; "
                      f"elapsed {time.perf_counter() - start:.0f} s)", flush=True)
            if out is not None:
                write_outputs(out, results, quick)
    return results


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tisph stability", description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="out/stability", metavar="DIR",
                        help="output directory (default: %(default)s)")
    parser.add_argument("--quick", action="store_true",
                        help="tiny resolutions and end times (seconds per case)")
    parser.add_argument("--cases", metavar="LIST",
                        help=f"comma-separated cases (default: all: {','.join(c.name for c in CASES)})")
    parser.add_argument("--formulations", metavar="LIST",
                        help="comma-separated formulations or variants (default: every formulation; "
                             "variants: " + ", ".join(variants.VARIANTS) + ")")
    parser.add_argument("--wall-limit", type=float, default=900.0, metavar="S",
                        help="wall-clock seconds per run before it is stopped (default: %(default)s)")
    parser.add_argument("--step-limit", type=int, default=200_000, metavar="K",
                        help="steps per run before it is stopped (default: %(default)s)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    return parser


def main(argv=None) -> int:
    from tisph.numerics.formulations import FORMULATIONS

    logging.basicConfig(level=logging.ERROR, format="%(levelname)s %(name)s: %(message)s")
    args = build_parser().parse_args(argv)
    try:
        cases = [c for c in CASES if c.name in variants.choose(args.cases, [c.name for c in CASES], "case")]
        formulations = variants.choose(args.formulations, variants.names(), "formulation", list(FORMULATIONS))
        if not args.wall_limit > 0 or args.step_limit <= 0:
            raise ValueError(f"--wall-limit and --step-limit must be positive, got {args.wall_limit}, "
                             f"{args.step_limit}")
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    run_suite(cases, formulations, args.quick, args.wall_limit, args.step_limit, out, args.quiet)
    if not args.quiet:
        print(f"wrote {out / 'stability.md'} and {out / 'stability.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Work-precision report: error against run time for every formulation on every scene.

    python -m tisph.tools.report [--out DIR] [--quick] [--scenes sod,contact,...]
        [--formulations standard,energy,...] [--rungs N,N,...] [--time wall|step]
        [--separate-processes] [--resume] [--timeout S]

For each scene (sod, contact, square, kh / blob where their modules exist, gamma_sod,
gamma_contact, gamma_square and shock_bubble) a resolution ladder of ``--n`` rungs runs for each
formulation, in this process through
:func:`tisph.apps.__main__.main` (the scene's command line: ``--formulation F --n N --out
DIR/runs/<scene>/<F>/n<N> --no-frames``).  Before each rung a warm-up run of the same command
with ``--max-steps 1`` compiles whatever the rung needs (tisph.numerics.engine shares compiled engines
between the runs of a process), so the rung itself compiles nothing; the warm-up's wall time is
reported as the rung's start-up (set-up, compilation when the engine is new, one step).
``--separate-processes`` runs every rung in a process of its own instead, where the stepping
time includes loading the kernels from Taichi's offline cache, or compiling them.
``standard+cond`` is standard SPH with the Price (2008) artificial conductivity
(``sph.conductivity = 1``).

Error and wall time come from each run's summary.json.  The error of a scene (``ScenePlan.error``):

* sod: L1 of rho against the exact Riemann solution at t = 0.2;
* contact: max |P/P0 - 1| at t = 1 (exact solution: the initial state);
* gamma_sod: L1 of rho against the exact two-material Riemann solution (gamma 1.4 | 5/3) at t = 0.2;
* gamma_contact: max |P/P0 - 1| at t = 1 of air against a helium-like gas at rest (the initial state);
* square: mean |rho - rho_exact| at t = 2 (rho_l1 of tisph.ics.square.square_error; v_rms too);
* gamma_square: the same with gamma 1.4 inside the square and 5/3 outside (docs/materials.md);
* shock_bubble: |V_ui / V_QK - 1|, the helium's upstream-interface velocity against Quirk & Karni's
  (1996) computed one (docs/materials.md);
* kh: the density field's L1 against the shipped grid reference at t = 1.5 (``field_l1_t1.5``,
  docs/reference.md), and |M(1.5) / M_finest(1.5) - 1| against the finest rung of the same
  formulation (from the rung's amplitude.csv); summary.json keeps |M(1.5) / 0.148 - 1|;
* blob: |f - f_grid| of the surviving cloud fraction f at 2 tau_KH against the shipped grid
  reference (``grid_fraction_error_t2tau``), and |f - f_finest| against the finest rung.

Writes DIR/report.md (one table per scene, and each formulation's error at one equal run time,
lowest first), DIR/report.csv (one row per scene, formulation and rung) and DIR/<scene>.png (error
against run time, log-log, one curve per formulation).  The run time is the rung's stepping
time (``--time step``, the default: the initial density and force passes and every step,
without start-up, output or compilation) or its wall_seconds (``--time wall``: everything the
run did).  A rung that steps for less than ``MEANINGFUL_SECONDS`` is marked: fixed per-step
costs (kernel launches, Python) dominate it, not the numerics.  ``--resume`` reuses finished
rungs, so a second call only redraws.  Prints one progress line per rung with the ladder's
elapsed time and an estimate of the time left.  ``--quick`` runs a ladder of tiny resolutions
and end times (under a second per rung) that checks the machinery, not the physics.
"""
from __future__ import annotations

import argparse
import contextlib
import csv
import importlib
import io
import json
import logging
import math
import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from tisph.output.atomic import atomic_write_csv, atomic_write_text
from tisph.scenes import scene_declaration
from tisph.tools import variants

log = logging.getLogger(__name__)

MEANINGFUL_SECONDS = 0.5
"""Stepping time under which a rung's run time says more about fixed per-step costs than about
the numerics (the report marks such rungs)."""
CONDUCTIVITY_VARIANT = "standard+cond"
DEFAULT_FORMULATIONS = ("standard", "energy", "standard-gradh", "energy-seed", CONDUCTIVITY_VARIANT)


# -- what each scene runs ------------------------------------------------------------------------

def _kh_amplitude(run_dir: Path, summary: dict, formulation: str) -> Optional[float]:
    """M(1.5) of a KH rung, from its amplitude.csv (column ``formulation``)."""
    from tisph.scenes.kh import REFERENCE_TIME, amplitude_at

    path = run_dir / "amplitude.csv"
    if not path.exists():
        return None
    times, values = [], []
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            if row.get(formulation) not in (None, ""):
                times.append(float(row["t"]))
                values.append(float(row[formulation]))
    return amplitude_at(times, values, REFERENCE_TIME)


def _blob_fraction(run_dir: Path, summary: dict, formulation: str) -> Optional[float]:
    return summary.get("errors", {}).get("fraction_t2tau")


@dataclass(frozen=True)
class ScenePlan:
    """A scene's ladder: rungs (``--n``), fixed settings, and which figure is its error.

    ``error`` names the key of summary.json ``errors`` plotted against wall time; where
    ``figure`` is given (a raw result read from the rung), ``vs_finest`` is its deviation from
    the finest rung of the same formulation (relative or absolute), and with ``error`` None
    that deviation is the plotted error.
    """

    scene: str
    dim: int
    rungs: tuple
    quick_rungs: tuple
    error: Optional[str]
    against: str
    t_end: Optional[float] = None
    quick_t_end: float = 0.01  # quick ladders: run times of tens of ms and up, growing 3x or more per rung
    sets: tuple = ()
    quick_sets: tuple = ()
    figure: Optional[Callable] = None
    figure_name: str = ""
    relative_to_finest: bool = True
    optional: bool = False

    def error_label(self) -> str:
        return self.error if self.error else f"{self.figure_name} vs finest"


PLANS = (
    ScenePlan("sod", 1, (200, 400, 800, 1600), (32, 128, 512), "L1_rho",
              "exact Riemann solution (Toro ch. 4), volume-weighted L1 of rho over [0.5, 1.5], t = 0.2",
              quick_t_end=0.1),
    ScenePlan("contact", 1, (100, 200, 400, 800), (16, 64, 256), "max_dP",
              "initial state: max |P/P0 - 1| at t = 1 (1:4 density jump)", quick_t_end=0.2),
    ScenePlan("square", 2, (16, 24, 32, 48), (8, 16, 32), "rho_l1",
              "initial state: mean |rho - rho_exact| at t = 2 (Saitoh & Makino 2013 square)",
              quick_t_end=0.2),
    ScenePlan("kh", 2, (16, 24, 32, 48), (8, 16, 32), "field_l1_t1.5",
              "grid reference (pyro 256^2, docs/reference.md): the density field's L1 at t = 1.5",
              t_end=1.5, quick_t_end=0.2, figure=_kh_amplitude, figure_name="M(1.5)", optional=True),
    ScenePlan("blob", 2, (16, 24, 32, 48), (10, 16, 28), "grid_fraction_error_t2tau",
              "grid reference (pyro, 32 cells per cloud radius, docs/reference.md): |f - f_grid| of the "
              "surviving cloud fraction at 2 tau_KH",
              sets=("blob.t_end_tau=2.0",), quick_sets=("blob.t_end_tau=2.0",), quick_t_end=0.05,
              figure=_blob_fraction, figure_name="cloud fraction(2 tau_KH)",
              relative_to_finest=False, optional=True),
    ScenePlan("gamma_sod", 1, (200, 400, 800, 1600), (32, 128, 512), "L1_rho",
              "exact two-material Riemann solution (gamma 1.4 | 5/3), volume-weighted L1 of rho over "
              "[0.5, 1.5], t = 0.2", quick_t_end=0.1),
    ScenePlan("gamma_contact", 1, (125, 250, 500, 1000), (32, 128, 512), "max_dP",
              "initial state: max |P/P0 - 1| at t = 1 (air | helium-like gas, 1 : 0.138)", quick_t_end=0.2),
    ScenePlan("gamma_square", 2, (16, 24, 32, 48), (8, 16, 32), "rho_l1",
              "initial state: mean |rho - rho_exact| at t = 2 (the square test, gamma 1.4 inside, 5/3 "
              "outside)", quick_t_end=0.2),
    ScenePlan("shock_bubble", 2, (12, 18, 27, 36), (9, 12, 16), "rel_error_V_ui",
              "Quirk & Karni's (1996) computed velocity of the helium's upstream interface: "
              "|V_ui / V_QK - 1| at t = 1.8 D / c0", quick_t_end=0.3))


def available_plans() -> list:
    """The plans whose scene module exists (kh and blob are optional)."""
    out = []
    for plan in PLANS:
        try:
            importlib.import_module(f"tisph.scenes.{plan.scene}")
        except ImportError:
            if not plan.optional:
                raise
            log.info("scene %s not available: left out of the report", plan.scene)
            continue
        out.append(plan)
    return out


# -- running one rung --------------------------------------------------------------------------

@dataclass
class Rung:
    plan: ScenePlan
    formulation: str
    n: int
    index: int
    out: Path
    summary: dict = field(default_factory=dict)
    status: str = "pending"
    wall: float = math.nan
    startup: float = math.nan  # wall seconds of the warm-up run (compilation where the engine was new)
    figure: Optional[float] = None
    finest_figure: Optional[float] = None


def rung_argv(rung: Rung, quick: bool) -> list:
    """Command-line arguments of the scene run for one rung."""
    plan = rung.plan
    argv = variants.cli_args(rung.formulation) + ["--n", str(rung.n), "--out", str(rung.out),
                                                  "--no-frames", "--quiet"]
    t_end = plan.quick_t_end if quick else plan.t_end
    if t_end is not None:
        argv += ["--t-end", repr(t_end)]
    for text in (plan.quick_sets if quick else plan.sets):
        argv += ["--set", text]
    scene = scene_declaration(plan.scene)
    if "run.snapshots" in scene.parameters():
        argv += ["--set", "run.snapshots=false"]
    return argv


def _run_in_process(scene_name: str, argv: list) -> tuple:
    """(exit status or None, captured output, failure text or None) of one scene run here."""
    from tisph.apps.__main__ import main  # the scene's command line, as ``tisph <scene>`` runs it

    buffer = io.StringIO()
    try:
        with contextlib.redirect_stdout(buffer), contextlib.redirect_stderr(buffer):
            return main([scene_name, *argv]), buffer.getvalue(), None
    except Exception as exc:  # a crashing rung is a result of the report, not its end
        return None, buffer.getvalue(), f"crashed: {type(exc).__name__}: {exc}"


def warm_up(rung: Rung, quick: bool) -> None:
    """One step of the rung's run, in this process and into a scratch directory, so that the rung
    finds its engine compiled; its wall time is the rung's start-up."""
    import tempfile

    with tempfile.TemporaryDirectory(prefix="tisph-warmup-") as scratch:
        argv = rung_argv(rung, quick)
        argv[argv.index("--out") + 1] = scratch
        t0 = time.perf_counter()
        _run_in_process(rung.plan.scene, argv + ["--max-steps", "1"])
        rung.startup = time.perf_counter() - t0


def run_rung(rung: Rung, quick: bool, in_process: bool, timeout: float) -> None:
    """Run one rung and read its summary.json; a failure is recorded in ``rung.status``.

    In process, a warm-up run first compiles what the rung needs (:func:`warm_up`)."""
    argv = rung_argv(rung, quick)
    rung.out.mkdir(parents=True, exist_ok=True)
    summary_path = rung.out / "summary.json"
    if summary_path.exists():
        summary_path.unlink()
    log_path = rung.out / "log.txt"
    if in_process:
        warm_up(rung, quick)
    t0 = time.perf_counter()
    failure = None
    if in_process:
        code, output, failure = _run_in_process(rung.plan.scene, argv)
        log_path.write_text(output)
    else:
        cmd = [sys.executable, "-m", f"tisph.apps.{rung.plan.scene}"] + argv
        try:
            with open(log_path, "w") as fh:
                code = subprocess.run(cmd, stdout=fh, stderr=subprocess.STDOUT, timeout=timeout).returncode
        except subprocess.TimeoutExpired:
            code = None
            failure = f"timed out after {timeout:g} s"
    elapsed = time.perf_counter() - t0
    if summary_path.exists():
        rung.summary = json.loads(summary_path.read_text())
        rung.status = rung.summary.get("status", "?")
        rung.wall = float(rung.summary.get("wall_seconds", elapsed))
    else:
        rung.wall = elapsed
        if failure is None:
            lines = [ln for ln in log_path.read_text().splitlines() if ln.strip()]
            failure = f"exit {code}: {lines[-1] if lines else 'no output'}"
        rung.status = failure
    if rung.plan.figure is not None and rung.summary:
        try:
            rung.figure = rung.plan.figure(rung.out, rung.summary, variants.base(rung.formulation))
        except (OSError, ValueError, KeyError) as exc:
            log.warning("could not read %s of %s: %s", rung.plan.figure_name, rung.out, exc)


def load_previous(rung: Rung) -> bool:
    """With --resume: take an earlier summary.json of this rung when it finished."""
    path = rung.out / "summary.json"
    if not path.exists():
        return False
    summary = json.loads(path.read_text())
    if summary.get("scene") != rung.plan.scene or summary.get("n_particles") is None:
        return False
    rung.summary = summary
    rung.status = summary.get("status", "?")
    rung.wall = float(summary.get("wall_seconds", math.nan))
    if rung.plan.figure is not None:
        rung.figure = rung.plan.figure(rung.out, summary, variants.base(rung.formulation))
    return True


# -- results -------------------------------------------------------------------------------

def step_seconds(rung: Rung) -> float:
    """Seconds the rung spent stepping (initialise included), without start-up and output
    (and without compilation, which the warm-up run did)."""
    run = ((rung.summary or {}).get("runs") or {}).get(variants.base(rung.formulation), {})
    value = run.get("step_seconds")
    return float(value) if value is not None else math.nan


def run_time(rung: Rung, basis: str) -> float:
    """The run time plotted for a rung: ``wall`` (summary wall_seconds) or ``step`` seconds."""
    return rung.wall if basis == "wall" else step_seconds(rung)


def rung_error(rung: Rung) -> Optional[float]:
    """The plotted error of a rung (None when the run has no such figure)."""
    if rung.plan.error is None:
        return vs_finest(rung)
    value = rung.summary.get("errors", {}).get(rung.plan.error) if rung.summary else None
    return abs(float(value)) if value is not None else None  # a signed relative error by its size


def vs_finest(rung: Rung) -> Optional[float]:
    value = rung.figure
    finest = rung.finest_figure
    if value is None or finest is None:
        return None
    if rung.plan.relative_to_finest:
        return abs(value / finest - 1.0) if finest != 0 else None
    return abs(value - finest)


def attach_finest(rungs: list) -> None:
    """Give every rung the figure of the finest finished rung of its scene and formulation."""
    groups = {}
    for r in rungs:
        groups.setdefault((r.plan.scene, r.formulation), []).append(r)
    for group in groups.values():
        done = [r for r in group if r.figure is not None]
        finest = max(done, key=lambda r: r.n).figure if done else None
        for r in group:
            r.finest_figure = finest


def _loglog_fit(curve) -> tuple:
    """Least-squares line through (log t, log e): returns (intercept, slope)."""
    lt = [math.log(t) for t, _ in curve]
    le = [math.log(e) for _, e in curve]
    mt, me = sum(lt) / len(lt), sum(le) / len(le)
    var = sum((x - mt) ** 2 for x in lt)
    slope = sum((x - mt) * (y - me) for x, y in zip(lt, le)) / var if var > 0 else 0.0
    return me - slope * mt, slope


def equal_time_winner(points: dict) -> dict:
    """Which formulation has the lowest error at equal run time.

    ``points``: formulation -> list of (run seconds, error).  Curves need two or more points
    with positive, finite values.  Where the time ranges of all curves overlap, each curve is
    interpolated linearly in log error against log time at the geometric middle T of the
    common range ("interpolated").  Otherwise each curve's least-squares power law
    e = A t^b is evaluated at T = the geometric mean of every point's time ("power-law fit",
    an extrapolation for some curves).  Returns {"time": T, "errors": {formulation: error at T},
    "winner": name, "method": ...}, or None values and no errors without any curve.
    """
    curves = {}
    for name, pts in points.items():
        good = sorted((t, e) for t, e in pts if t is not None and e is not None and t > 0 and e > 0
                      and math.isfinite(t) and math.isfinite(e))
        if len(good) >= 2 and good[0][0] < good[-1][0]:
            curves[name] = good
    if not curves:
        return {"time": None, "errors": {}, "winner": None, "method": None}
    lo = max(c[0][0] for c in curves.values())
    hi = min(c[-1][0] for c in curves.values())
    errors = {}
    if lo <= hi:
        method = "interpolated"
        T = math.sqrt(lo * hi)
        lt = math.log(T)
        for name, c in curves.items():
            for (t0, e0), (t1, e1) in zip(c, c[1:]):
                if t0 <= T <= t1:
                    s = 0.0 if t1 == t0 else (lt - math.log(t0)) / (math.log(t1) - math.log(t0))
                    errors[name] = math.exp(math.log(e0) + s * (math.log(e1) - math.log(e0)))
                    break
    else:
        method = "power-law fit"
        times = [t for c in curves.values() for t, _ in c]
        T = math.exp(sum(math.log(t) for t in times) / len(times))
        for name, c in curves.items():
            a, b = _loglog_fit(c)
            errors[name] = math.exp(a + b * math.log(T))
    winner = min(errors, key=errors.get) if errors else None
    return {"time": T, "errors": errors, "winner": winner, "method": method}


QUICK_CAVEAT = ("quick ladder: tiny resolutions and end times that check the machinery; this ranking "
                "says nothing about the formulations' accuracy")


def verdict_sentence(verdict: dict, plan, basis: str, quick: bool, bold: bool = False) -> str:
    """What an equal-time comparison found, in words a user can act on: the time compared at, every
    formulation's error there, lowest first, how it was obtained, and (``quick``) that it is not physics."""
    if not verdict["winner"]:
        return "No formulation has two rungs with an error: no equal-time comparison."
    ranked = sorted(verdict["errors"].items(), key=lambda kv: kv[1])
    best = f"**{ranked[0][0]}**" if bold else ranked[0][0]
    detail = ", ".join(f"{k} {v:.3g}" for k, v in ranked[1:])
    how = ("log-log interpolation inside the common range" if verdict["method"] == "interpolated"
           else "power-law fit of each curve; the time ranges do not overlap")
    text = (f"At equal {basis} time ({verdict['time']:.3g} s; {how}) the lowest {plan.error_label()} is "
            f"{best}'s, {ranked[0][1]:.3g}" + (f" (then {detail})" if detail else "") + ".")
    return text + (f"  ({QUICK_CAVEAT}.)" if quick else "")


CSV_FIELDS = ("scene", "formulation", "rung", "n", "n_particles", "steps", "t_reached", "wall_seconds",
              "step_seconds", "startup_seconds", "status", "error_name", "error", "figure", "vs_finest",
              "errors", "energy_drift", "momentum_drift")


def rung_row(rung: Rung) -> dict:
    s = rung.summary or {}
    run = (s.get("runs") or {}).get(variants.base(rung.formulation), {})
    steps = s.get("steps")
    cons = s.get("conservation") or {}
    errors = s.get("errors") or {}
    return {
        "scene": rung.plan.scene, "formulation": rung.formulation, "rung": rung.index, "n": rung.n,
        "n_particles": s.get("n_particles"), "steps": steps if not isinstance(steps, dict) else None,
        "t_reached": s.get("t_end"), "wall_seconds": rung.wall, "step_seconds": run.get("step_seconds"),
        "startup_seconds": rung.startup if math.isfinite(rung.startup) else None, "status": rung.status,
        "error_name": rung.plan.error_label(), "error": rung_error(rung),
        "figure": rung.figure, "vs_finest": vs_finest(rung) if rung.plan.figure else None,
        "errors": ";".join(f"{k}={v:.6g}" for k, v in errors.items() if isinstance(v, (int, float))),
        "energy_drift": cons.get("energy"), "momentum_drift": cons.get("momentum")}


def write_csv(path: Path, rows: list) -> None:
    atomic_write_csv(path, CSV_FIELDS, ({k: ("" if v is None else v) for k, v in row.items()}
                                        for row in rows))


def _fmt(value, spec=".3g") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return format(value, spec) if isinstance(value, (int, float)) else str(value)


def write_plot(path: Path, plan: ScenePlan, rungs: list, formulations: list, basis: str = "step") -> bool:
    """Log-log error against wall time, one curve per formulation; False when nothing to plot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tisph.output.atomic import atomic_path

    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    plotted = False
    for name in formulations:
        pts = sorted(((run_time(r, basis), rung_error(r), r.n) for r in rungs if r.formulation == name
                      and rung_error(r) is not None and rung_error(r) > 0 and run_time(r, basis) > 0),
                     key=lambda p: p[2])  # joined in ladder order
        if not pts:
            continue
        plotted = True
        ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", label=name)
        for t, e, n in pts:
            ax.annotate(str(n), (t, e), textcoords="offset points", xytext=(3, 3), fontsize=7)
    if not plotted:
        plt.close(fig)
        return False
    ax.set_xlabel("wall time per run [s]" if basis == "wall"
                  else "stepping time per run [s], compilation excluded")
    ax.set_ylabel(plan.error_label())
    ax.set_title(f"{plan.scene}: error against run time (labels: n)", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return True


def write_markdown(path: Path, plans: list, rungs: list, formulations: list, settings: dict) -> dict:
    """DIR/report.md; returns {scene: equal_time_winner result}."""
    lines = ["# Work-precision report", "",
             f"Ladder: {'quick' if settings['quick'] else 'default'}; rungs run "
             f"{'in one process' if settings['in_process'] else 'each in its own process'}; "
             f"{settings['cpus']} CPU cores, load average {settings['load_start']} at the start and "
             f"{settings['load_end']} at the end (wall times on a shared machine are noisy).",
             f"Total wall time {settings['elapsed']:.0f} s.  "
             + "".join(f"`{f}` is {variants.VARIANTS[f][2]}.  " for f in formulations
                       if f in variants.VARIANTS)
             + ("start-up s: the warm-up run before the rung (set-up, compilation where the engine "
                "was new, one step); wall s: the rung's wall_seconds (set-up, stepping, evaluation, "
                "no compilation); step s: the initial passes and the steps alone.  "
                if settings["in_process"] else
                "wall s: the run's wall_seconds (start-up, kernel compilation, stepping, evaluation); "
                "step s: the initial passes and the steps, with the kernels' compilation or loading.  ")
             + f"Curves and the equal-time comparison use {settings.get('time', 'step')} time.  "
             f"A step time marked * is under {MEANINGFUL_SECONDS:g} s: fixed per-step costs (kernel "
             "launches, Python) dominate it, not the numerics.", ""]
    verdicts = {}
    for plan in plans:
        mine = [r for r in rungs if r.plan is plan]
        lines += [f"## {plan.scene}", "", f"Error: {plan.error_label()} against the {plan.against}.", ""]
        header = "| formulation | n | particles | steps | start-up s | wall s | step s |"
        rule = "|---|---:|---:|---:|---:|---:|---:|"
        if plan.error is not None:
            header += f" {plan.error} |"
            rule += "---:|"
        if plan.figure is not None:
            header += f" {plan.figure_name} | vs finest |"
            rule += "---:|---:|"
        header += " status |"
        rule += "---|"
        lines += [header, rule]
        for r in mine:
            row = rung_row(r)
            step = step_seconds(r)
            mark = "*" if math.isfinite(step) and step < MEANINGFUL_SECONDS else ""
            text = (f"| {r.formulation} | {r.n} | {_fmt(row['n_particles'], 'd')} | "
                    f"{_fmt(row['steps'], 'd')} | {_fmt(r.startup, '.2f')} | {_fmt(r.wall, '.2f')} | "
                    f"{_fmt(step, '.3f')}{mark} |")
            if plan.error is not None:
                text += f" {_fmt(rung_error(r), '.4g')} |"
            if plan.figure is not None:
                text += f" {_fmt(r.figure, '.4g')} | {_fmt(vs_finest(r), '.3g')} |"
            text += f" {r.status} |"
            lines.append(text)
        basis = settings.get("time", "step")
        verdict = equal_time_winner({f: [(run_time(r, basis), rung_error(r)) for r in mine
                                         if r.formulation == f]
                                     for f in formulations})
        verdicts[plan.scene] = verdict
        lines.append("")
        startup = {f: t for (scene, f), t in settings.get("ladder_startup", {}).items()
                   if scene == plan.scene}
        if startup:
            lines += ["Start-up before each ladder (one step of its largest rung, compiling the engines "
                      "the ladder uses unless an earlier ladder left them): "
                      + ", ".join(f"{f} {t:.2f} s" for f, t in startup.items()) + ".", ""]
        lines.append(verdict_sentence(verdict, plan, basis, settings["quick"], bold=True))
        finest = {}
        for f in formulations if plan.error is not None else ():  # vs-finest errors are 0 there
            done = [r for r in mine if r.formulation == f and rung_error(r) is not None]
            if done:
                best = max(done, key=lambda r: r.n)
                finest[f] = rung_error(best)
        if finest:
            best = min(finest, key=finest.get)
            lines.append(f"Lowest error at the finest rung: {best} ({finest[best]:.3g}).")
        if (path.parent / f"{plan.scene}.png").exists():
            lines += ["", f"![{plan.scene}]({plan.scene}.png)"]
        lines.append("")
    atomic_write_text(path, "\n".join(lines) + "\n")
    return verdicts


# -- the whole ladder ------------------------------------------------------------------------

class LadderProgress:
    """One line per rung: done / total, elapsed, and an estimate of the time left.

    The estimate scales each scene's measured cost per rung as n^(d+1) (particles times steps);
    rungs of scenes with no finished rung yet are left out of it (the line says so).
    """

    def __init__(self, rungs: list, quiet: bool = False):
        self.rungs = rungs
        self.start = time.perf_counter()
        self.quiet = quiet

    def estimate_left(self) -> tuple:
        rate = {}
        for r in self.rungs:
            if r.status != "pending" and math.isfinite(r.wall) and r.wall > 0:
                rate.setdefault(r.plan.scene, []).append(r.wall / r.n ** (r.plan.dim + 1))
        left, unknown = 0.0, 0
        for r in self.rungs:
            if r.status == "pending":
                if r.plan.scene in rate:
                    k = sorted(rate[r.plan.scene])[len(rate[r.plan.scene]) // 2]
                    left += k * r.n ** (r.plan.dim + 1)
                else:
                    unknown += 1
        return left, unknown

    def report(self, rung: Rung) -> None:
        if self.quiet:
            return
        done = sum(r.status != "pending" for r in self.rungs)
        elapsed = time.perf_counter() - self.start
        left, unknown = self.estimate_left()
        more = f" + {unknown} rungs not yet estimated" if unknown else ""
        err = rung_error(rung) if rung.plan.error else rung.figure
        print(f"[{done:3d}/{len(self.rungs)}] {rung.plan.scene:8s} {rung.formulation:15s} n = {rung.n:4d}: "
              f"{_fmt(rung.wall, '.1f')} s, {rung.plan.error or rung.plan.figure_name} = {_fmt(err, '.4g')}, "
              f"{rung.status}   (elapsed {elapsed:.0f} s, about {left:.0f} s left{more})", flush=True)


def _load_average() -> str:
    try:
        return "%.1f" % os.getloadavg()[0]
    except OSError:
        return "?"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tisph report", description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="out/report", metavar="DIR",
                        help="output directory (default: %(default)s)")
    parser.add_argument("--quick", action="store_true",
                        help="tiny ladder (seconds per rung): checks the machinery")
    parser.add_argument("--scenes", metavar="LIST",
                        help="comma-separated scenes (default: every available one)")
    parser.add_argument("--formulations", metavar="LIST",
                        help=f"comma-separated formulations (default: {','.join(DEFAULT_FORMULATIONS)})")
    parser.add_argument("--rungs", metavar="LIST",
                        help="comma-separated --n values for every scene (overrides the ladders)")
    parser.add_argument("--separate-processes", action="store_true",
                        help="run every rung in a process of its own (its stepping time then includes "
                             "loading or compiling the kernels)")
    parser.add_argument("--in-process", action="store_true",
                        help="run the rungs in this process (the default)")
    parser.add_argument("--resume", action="store_true",
                        help="keep rungs whose summary.json is already there")
    parser.add_argument("--timeout", type=float, default=3600.0, metavar="S",
                        help="seconds per rung (default: %(default)s)")
    parser.add_argument("--time", choices=("wall", "step"), default="step",
                        help="run time of the curves: the rung's stepping time, compilation excluded, or its "
                             "whole wall time (default: %(default)s)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    return parser


def run_report(args) -> dict:
    plans_all = available_plans()
    names = [p.scene for p in plans_all]
    chosen = variants.choose(args.scenes, names, "scene")
    plans = [p for p in plans_all if p.scene in chosen]
    formulations = variants.choose(args.formulations, variants.names(), "formulation", DEFAULT_FORMULATIONS)
    if args.rungs:
        try:
            custom = tuple(int(v) for v in args.rungs.split(","))
        except ValueError:
            raise ValueError(f"--rungs must be comma-separated integers, got {args.rungs!r}") from None
        if any(v <= 0 for v in custom):
            raise ValueError(f"--rungs must be positive, got {args.rungs!r}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rungs = []
    for plan in plans:
        ladder = custom if args.rungs else (plan.quick_rungs if args.quick else plan.rungs)
        for f in formulations:
            for k, n in enumerate(ladder):
                rungs.append(Rung(plan, f, n, k, out / "runs" / plan.scene / f / f"n{n}"))
    if args.separate_processes and args.in_process:
        raise ValueError("--separate-processes and --in-process exclude each other")
    in_process = not args.separate_processes
    settings = {"quick": args.quick, "in_process": in_process, "cpus": os.cpu_count(),
                "load_start": _load_average(), "time": args.time}
    progress = LadderProgress(rungs, args.quiet)
    t0 = time.perf_counter()
    ladder_startup = {}
    for rung in rungs:
        if not (args.resume and load_previous(rung)):
            ladder = (rung.plan.scene, rung.formulation)
            if in_process and ladder not in ladder_startup:
                # one step of the largest rung first: its engine then holds every rung of the ladder
                largest = max((r for r in rungs if (r.plan.scene, r.formulation) == ladder),
                              key=lambda r: r.n)
                warm_up(largest, args.quick)
                ladder_startup[ladder] = largest.startup
            run_rung(rung, args.quick, in_process, args.timeout)
        progress.report(rung)
    settings["ladder_startup"] = ladder_startup
    settings["elapsed"] = time.perf_counter() - t0
    settings["load_end"] = _load_average()
    attach_finest(rungs)
    write_csv(out / "report.csv", [rung_row(r) for r in rungs])
    for plan in plans:
        write_plot(out / f"{plan.scene}.png", plan, [r for r in rungs if r.plan is plan], formulations,
                   args.time)
    verdicts = write_markdown(out / "report.md", plans, rungs, formulations, settings)
    return {"rungs": rungs, "verdicts": verdicts, "out": out, "plans": plans}


def main(argv=None) -> int:
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        result = run_report(args)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not args.quiet:
        plans = {plan.scene: plan for plan in result["plans"]}
        for scene, verdict in result["verdicts"].items():
            print(f"{scene}: {verdict_sentence(verdict, plans[scene], args.time, args.quick)}")
        print(f"wrote {result['out'] / 'report.md'}, report.csv and the plots")
    return 0


if __name__ == "__main__":
    sys.exit(main())

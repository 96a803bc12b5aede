"""A water drop at rest in air: ``python -m tisph.apps.water_drop``.

A disc of water, a stiffened gas of gamma 4.4 and p_inf 6e8 Pa (material 1, ``eos1.gamma``,
``eos1.p_inf``; Saurel & Abgrall 1999), at rho 1000 kg/m^3, of radius ``water_drop.radius``
(0.25 m) at the centre of the periodic box [0, 1)^2 m, in air, an ideal gas of gamma 1.4
(material 0, ``eos.gamma``), at rho 1 kg/m^3, both at rest at the one pressure P0 =
``water_drop.pressure``, SI units.  The exact solution is the initial state: the question is how
long each formulation holds it (docs/materials.md, "A water drop at rest").

**Particles** (tisph.ics.drop): one cubic lattice of ``run.n`` points per metre, each point
water inside the disc and air outside, so the volumes (and the energy form's H) are continuous
across the contact and the masses jump by 1000; each particle's u from its own material's
u(rho, P0).  ``water_drop.start = own`` instead takes each particle's u from its formulation's
own density of that lattice (:func:`tisph.ics.relax.energies_at_pressure`), so that every
formulation starts at P = P0 where it measures it.

**P0.**  The water's pressure (gamma - 1) rho u - gamma p_inf is a small difference of large
terms: a relative error delta of its density gives a pressure error of (P0 + gamma p_inf) delta
at fixed u and gamma (P0 + p_inf) delta along an adiabat, 26,400 delta relative to P0 at 1e5 Pa
either way but 3.6 and 7.0 delta at 1e9 Pa, the default.  The lattice's own kernel-sum error of
the density (2.4e-4 with the cubic kernel at eta 1.2) is then 0.09% of P0 at 1e9 Pa and 640% at
1e5 Pa.

**Time** in the drop's sound-crossing time t_cross = 2 R / c_water, c_water^2 =
gamma (P0 + p_inf) / rho_water: the run lasts ``water_drop.t_end_crossings`` (10) of them with
an output every ``water_drop.output_crossings`` (1/4), unless ``run.t_end`` / ``run.output_dt``
are given.

**Diagnostics** at every output: ``max_dP`` = max_i |P_i / P0 - 1| over all particles (each
formulation's own P_i), in DIR/pressure_error.csv, and the drop's area A / A0, in
DIR/drop_area.csv, with A = 4 pi sqrt(det C) from the covariance C of the water particles'
positions about their mean (the area of the uniform ellipse of that second moment: exact for a
uniformly filled disc or ellipse, and independent of any formulation's volume element).
**Errors** at the end: ``t_leave_P`` and ``t_leave_A``, the first output time (in t_cross) at
which max_dP or |A / A0 - 1| exceeds ``water_drop.tolerance`` (1%), each None where it does not
within the run (a run that stops early leaves both at the time it stopped, unless it left before);
``max_dP`` and ``area_error`` = A / A0 - 1 at the end; ``max_dP_worst`` over every output.
DIR/water_drop.png: the final particles of each run coloured by P / P0 - 1.
"""
from __future__ import annotations

import math

import numpy as np

from tisph.ics.drop import INNER, region_initial_state
from tisph.numerics import eos
from tisph.numerics.eos import IdealGas, StiffenedGas
from tisph.params import Param
from tisph.scenes.base import Scene
from tisph.scenes.outputs import Diagnostic

NAME = "water_drop"
AIR, WATER = IdealGas(1.4), StiffenedGas(4.4, 6.0e8)
RHO_AIR, RHO_WATER = 1.0, 1000.0  # kg/m^3
BOX = (1.0, 1.0)  # m
STARTS = ("lattice", "own")
DEFAULT_PRESSURE = 1.0e9
DEFAULT_RADIUS = 0.25
T_END_CROSSINGS = 10.0
OUTPUT_CROSSINGS = 0.25


def materials(params) -> tuple:
    """(air, water): the run's equations of state, materials 0 and 1."""
    return eos.material_table(params, 2)


def sound_speed(water, pressure: float) -> float:
    """The sound speed (m/s) of the equation of state ``water`` at (rho_water, ``pressure``)."""
    return float(water.sound_speed(RHO_WATER, water.internal_energy(RHO_WATER, pressure)))


def water_sound_speed(params) -> float:
    return sound_speed(materials(params)[INNER], params[f"{NAME}.pressure"])


def crossing_time(params) -> float:
    """The drop's sound-crossing time 2 R / c_water (s), c_water at (rho_water, P0)."""
    return 2.0 * params[f"{NAME}.radius"] / water_sound_speed(params)


#: t_cross at the defaults (the defaults of run.t_end and run.output_dt).
DEFAULT_CROSSING = 2.0 * DEFAULT_RADIUS / sound_speed(WATER, DEFAULT_PRESSURE)


def build(params):
    return region_initial_state(params["run.n"], materials=materials(params), rho_outer=RHO_AIR,
                                rho_inner=RHO_WATER, pressure=params[f"{NAME}.pressure"],
                                radius=params[f"{NAME}.radius"], box=BOX, eta=params["sph.eta"])


def prepare(state, params, config):
    """Each formulation's start: the lattice's energies, or (start = own) those at its own density."""
    if params[f"{NAME}.start"] == "lattice":
        return state.copy()
    from tisph.ics.relax import energies_at_pressure

    return energies_at_pressure(state, config, params[f"{NAME}.pressure"])


def prepare_status(params) -> str:
    return "u from its own density at P0" if params[f"{NAME}.start"] == "own" else ""


def pressure_error(sim, params) -> float:
    """max_i |P_i / P0 - 1| over every particle (the formulation's own P_i)."""
    return float(np.max(np.abs(sim.derived()["P"] / params[f"{NAME}.pressure"] - 1.0)))


def drop_area(sim, params) -> float:
    """4 pi sqrt(det C), C the covariance of the water particles' positions (module docstring)."""
    state = sim.store_state()
    return second_moment_area(state.x[state.material == INNER], np.asarray(BOX))


def second_moment_area(points, box) -> float:
    """The area of the uniform ellipse with the second moment of ``points`` (N, 2) about their
    mean, the offsets taken from the box's centre with the periodic minimum image."""
    offset = np.asarray(points, dtype=np.float64) - 0.5 * box
    offset -= box * np.round(offset / box)
    if len(offset) < 3:
        return float("nan")
    return float(4.0 * math.pi * math.sqrt(max(np.linalg.det(np.cov(offset.T, bias=True)), 0.0)))


def _area_ratio(run, params) -> tuple:
    points = run.series.get("area", [])
    times = [t for t, _ in points]
    if not points or not points[0][1] > 0:
        return times, [float("nan")] * len(points)
    return times, [a / points[0][1] for _, a in points]


def _in_crossings(t, params) -> float:
    return t / crossing_time(params)


def _bounds(ax, ctx) -> None:
    tol = ctx.params[f"{NAME}.tolerance"]
    ax.axhline(tol, color="0.4", ls="--", lw=0.8, label=f"the bound, {tol:g}")


def _area_bounds(ax, ctx) -> None:
    tol = ctx.params[f"{NAME}.tolerance"]
    for level, label in ((1.0 - tol, f"the bounds, 1 -+ {tol:g}"), (1.0 + tol, None)):
        ax.axhline(level, color="0.4", ls="--", lw=0.8, label=label)


PRESSURE = Diagnostic(name="max_dP", measure=pressure_error, label="max |P / P0 - 1|",
                      csv="pressure_error.csv", plot="pressure_error.png", summary_key="pressure_error",
                      x=("t / t_cross", _in_crossings), log_y=True, decorate=_bounds, legend="upper left",
                      title=lambda ctx: f"water drop at P0 = {ctx.params[f'{NAME}.pressure']:.3g} Pa")
AREA = Diagnostic(name="area", measure=drop_area, label="A / A0", csv="drop_area.csv", plot="drop_area.png",
                  summary_key="drop_area", values=_area_ratio, x=("t / t_cross", _in_crossings),
                  decorate=_area_bounds, legend="upper left",
                  title=lambda ctx: "the drop's area (second moment of the water particles)")


def first_outside(times, values, tolerance: float):
    """The first time whose value is above ``tolerance`` or not finite; None if there is none."""
    for t, value in zip(times, values):
        if not (math.isfinite(value) and value <= tolerance):
            return t
    return None


def evaluate(run, params) -> dict:
    tcross = crossing_time(params)
    tol = params[f"{NAME}.tolerance"]
    times, dP = PRESSURE.series(run, params)
    _, ratio = AREA.series(run, params)
    dA = [abs(r - 1.0) for r in ratio]
    stopped = run.status != "ok"
    out = {}
    for key, values in (("t_leave_P", dP), ("t_leave_A", dA)):
        t = first_outside(times, values, tol)
        if t is None and stopped:
            t = run.sim.time
        out[key] = None if t is None else t / tcross
    out["max_dP"] = pressure_error(run.sim, params)
    out["area_error"] = drop_area(run.sim, params) / run.series["area"][0][1] - 1.0
    out["max_dP_worst"] = max((v if math.isfinite(v) else math.inf for v in dP), default=math.nan)
    return out


def finish(ctx) -> None:
    params = ctx.params
    ctx.extra.setdefault("summary", {})[NAME] = {
        "t_cross": crossing_time(params), "c_water": water_sound_speed(params),
        "pressure": params[f"{NAME}.pressure"], "radius": params[f"{NAME}.radius"],
        "tolerance": params[f"{NAME}.tolerance"], "start": params[f"{NAME}.start"]}
    if params["run.frames"]:
        draw_pressures(ctx.out / f"{NAME}.png", ctx.runs, params)


def draw_pressures(path, runs, params) -> None:
    """A panel per run: its particles now, coloured by P / P0 - 1 (clipped to twice the
    tolerance), the water drawn larger and outlined, the initial drop's edge dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tisph.output.atomic import atomic_path

    p0, tol = params[f"{NAME}.pressure"], params[f"{NAME}.tolerance"]
    fig, axes = plt.subplots(1, len(runs), figsize=(4.4 * len(runs) + 0.8, 4.6), squeeze=False)
    size = max(1.0, 6000.0 / runs[0].sim.n)
    image = None
    for ax, run in zip(axes[0], runs):
        state = run.sim.state()
        dP = run.sim.derived()["P"] / p0 - 1.0
        water = state.material == INNER
        for mine, scale, edge in ((~water, 0.5, 0.0), (water, 1.0, 0.4)):
            image = ax.scatter(state.x[mine, 0], state.x[mine, 1], c=dP[mine], s=scale * size, lw=edge,
                               edgecolors="0.2", cmap="coolwarm", vmin=-2.0 * tol, vmax=2.0 * tol)
        ax.add_patch(plt.Circle((0.5 * BOX[0], 0.5 * BOX[1]), params[f"{NAME}.radius"], fill=False,
                                ls="--", lw=0.8, color="0.2"))
        ax.set_aspect("equal")
        ax.set_xlim(0, BOX[0])
        ax.set_ylim(0, BOX[1])
        config = run.sim.config
        weight = f", {config.volume_weight} weight" if config.formulation == "energy" else ""
        if config.volume_weight == "lagged":
            weight += f", alpha {config.weight_alpha:g}"
        ax.set_title(f"{run.formulation}{weight}, t = {run.sim.time / crossing_time(params):.3g} t_cross\n"
                     f"max |P/P0 - 1| = {np.max(np.abs(dP)):.3g}", fontsize=9)
    fig.colorbar(image, ax=axes[0].tolist(), label="P / P0 - 1 (clipped)", shrink=0.85)
    fig.suptitle(f"water drop in air at P0 = {p0:.3g} Pa", fontsize=10)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)


def validate(params) -> None:
    from tisph.ics.drop import check_region

    check_region(params["run.n"], np.asarray(BOX), shape="disc", radius=params[f"{NAME}.radius"])


def derive(params) -> None:
    """run.t_end and run.output_dt in sound-crossing times of the drop, where the user gave none."""
    tcross = crossing_time(params)
    for key, value in (("run.t_end", params[f"{NAME}.t_end_crossings"] * tcross),
                       ("run.output_dt", params[f"{NAME}.output_crossings"] * tcross)):
        if params.source(key) in ("default", "scene"):
            params.set(key, value, source="scene")


SCENE = Scene(
    name=NAME,
    description="A water drop (a stiffened gas) at rest in air, density ratio 1000, periodic 1 m box, SI "
                "units; how long each formulation holds the pressure and the drop's area.",
    dim=lambda params: 2, defaults={
        "run.n": 24, "run.t_end": T_END_CROSSINGS * DEFAULT_CROSSING,
        "run.output_dt": OUTPUT_CROSSINGS * DEFAULT_CROSSING,
        "sph.balsara": True,
        f"{NAME}.pressure": Param(DEFAULT_PRESSURE, "P0, the uniform pressure (Pa)", above=0.0),
        f"{NAME}.radius": Param(DEFAULT_RADIUS, "the drop's radius (m; the box is 1 m)", above=0.0),
        f"{NAME}.tolerance": Param(0.01, "the bound on max |P/P0 - 1| and |A/A0 - 1| of the errors' "
                                         "t_leave_P, t_leave_A", above=0.0),
        f"{NAME}.start": Param("lattice", "u from the lattice's densities (lattice) or from each "
                                          "formulation's own density at t = 0 (own)", choices=STARTS),
        f"{NAME}.t_end_crossings": Param(T_END_CROSSINGS, "end time in sound-crossing times of the drop "
                                                          "(sets run.t_end unless given)", above=0.0),
        f"{NAME}.output_crossings": Param(OUTPUT_CROSSINGS, "output interval in sound-crossing times "
                                                            "(sets run.output_dt unless given)", above=0.0)},
    materials=(AIR, WATER), diagnostics=(PRESSURE, AREA),
    build=build, evaluate=evaluate, validate=validate, derive=derive, prepare=prepare,
    prepare_status=prepare_status, finish=finish, outputs=(f"{NAME}.png",))

"""The shock-bubble interaction: ``python -m tisph.apps.shock_bubble``.

A Mach 1.22 planar shock in air (material 0, gamma 1.4, ``eos.gamma``) reaches a cylinder of
helium (material 1, ``eos1.gamma``), after the experiment of Haas & Sturtevant (1987, J. Fluid
Mech. 181, 41) as Quirk & Karni (1996, J. Fluid Mech. 318, 129) computed it: the initial state
is tisph.ics.shock_bubble's (``shock_bubble.variant``: "quirk-karni", helium with air in it,
gamma 1.648 at 0.182 of the air's density, or "pure", gamma 5/3 at 0.138).  Units: lengths in
the cylinder's diameter D, velocities in the pre-shock air's sound speed c0, times in D / c0
(145 microseconds in the experiment).  The periodic box is 9.5 D by 1.78 D (the test section's
width); the shock reaches the cylinder at t_hit = 0.082 and leaves it at t_pass = 0.902; the run
ends at t = 1.8 (the end of the fitted windows below, before t_clean = 2.5, when the rarefactions
from the box's x faces reach the cylinder).  ``run.n`` is the number of particles per D in the
air ahead of the shock.

Diagnostics at every output: the helium's upstream and downstream interfaces on the axis,
x_ui and x_di (tisph.analysis.shock_bubble.interface_positions: the extreme helium particles
within one helium particle spacing of the axis).  Errors at the end: their velocities, least-squares
slopes (fit_velocity) over the windows of Haas & Sturtevant (1987) converted to D / c0 and counted
from t_hit, in units of c0: ``V_ui`` (the upstream interface until the air jet forms, 0 to 0.1 ms),
``V_j`` (the jet's head, 0.1 to 0.25 ms) and ``V_di`` (the downstream interface, from the time the
refracted shock, moving at Quirk & Karni's V_R, has crossed the cylinder, to 0.25 ms), each with
``rel_error_<V>`` = V / V_QK - 1 against Quirk & Karni's computed value (ICASE Report 94-75,
table 3; tisph.analysis.shock_bubble.PUBLISHED_VELOCITIES).  summary.json's ``shock_bubble`` holds
the published velocities in c0, the windows and the set-up's times.

``shock_bubble.variant = water``: the cylinder is a water column, a stiffened gas (material 1's
``eos1.p_inf``), hit by a Mach 1.47 shock (tisph.ics.shock_bubble.LIQUIDS; docs/materials.md);
no published velocities apply, and the errors are the shifts of its upstream and downstream edges
on the axis over the run, ``dx_ui`` and ``dx_di`` (in D).

Frames: the whole box, the runs one above the other, coloured by ``shock_bubble.field`` (density
or material, the volume fraction of helium).  DIR/shock_bubble_frames.png: the region x in
[3, 7] at the four ``shock_bubble.montage_times``, density and material of each run.
"""
from __future__ import annotations

import logging
import math

from tisph.analysis.shock_bubble import (
    AIR_GAMMA,
    EARLY_WINDOW_END,
    PUBLISHED_VELOCITIES,
    VELOCITY_WINDOWS,
    interface_positions,
    published_in_sound_speeds,
    time_unit,
)
from tisph.ics.shock_bubble import (
    HELIUM,
    LIQUIDS,
    VARIANTS,
    shock_bubble_initial_state,
    shock_bubble_parameters,
)
from tisph.numerics.eos import IdealGas, StiffenedGas
from tisph.params import Param
from tisph.scenes.base import Scene
from tisph.scenes.outputs import Diagnostic, Frames, time_list

log = logging.getLogger(__name__)

NAME = "shock_bubble"
#: The colour limits of the frames' fields.
FIELD_LIMITS = {"density": (0.1, 2.0), "material": (0.0, 1.0)}
FIELD_CMAPS = {"density": "viridis", "material": "coolwarm"}
#: The region the montage shows, ((x0, x1), (y0, y1)) in D: the cylinder and its wake (y: the box).
MONTAGE_X = (3.0, 7.0)
#: The velocities fitted at the end.
FITTED = ("V_ui", "V_j", "V_di")


def setup(params) -> dict:
    """tisph.ics.shock_bubble.shock_bubble_parameters for the run's variant."""
    return shock_bubble_parameters(variant=params[f"{NAME}.variant"])


def build(params):
    return shock_bubble_initial_state(params["run.n"], eta=params["sph.eta"],
                                      variant=params[f"{NAME}.variant"])


def _band(params) -> float:
    """Half the width of the band about the axis in which the interfaces are taken: one spacing
    of the helium's lattice, (m / rho_helium)^(1/2) with m = rho_air / n^2 (a liquid: the air's
    spacing 1 / n)."""
    p = setup(params)
    if p["lattice"] == "spacing":
        return 1.0 / params["run.n"]
    return math.sqrt(p["rho_air"] / p["rho_helium"]) / params["run.n"]


def interfaces(sim, params) -> tuple:
    """(x_ui, x_di): the helium's upstream and downstream edges on the axis now (a minimum and a
    maximum: the store's order serves)."""
    state = sim.store_state()
    p = setup(params)
    return interface_positions(state.x, state.material, axis_y=float(p["centre"][1]),
                               half_width=_band(params), bubble=HELIUM)


def windows(params) -> dict:
    """The fitted velocities' windows of time, in D / c0 (module docstring)."""
    p = setup(params)
    unit = time_unit()
    t_hit = p["t_hit"]
    crossed = 1.0 / published_in_sound_speeds()["V_R"]["computed"]  # the refracted shock across D
    out = {name: (t_hit + lo / unit, t_hit + hi / unit) for name, (lo, hi) in VELOCITY_WINDOWS.items()}
    out["V_di"] = (t_hit + crossed, t_hit + EARLY_WINDOW_END / unit)
    return out


UPSTREAM = Diagnostic(name="x_ui", measure=lambda sim, params: interfaces(sim, params)[0],
                      label="upstream interface x / D", csv="interface_upstream.csv",
                      summary_key="interface_upstream")
DOWNSTREAM = Diagnostic(name="x_di", measure=lambda sim, params: interfaces(sim, params)[1],
                        label="downstream interface x / D", csv="interface_downstream.csv",
                        summary_key="interface_downstream")


def evaluate(run, params) -> dict:
    if params[f"{NAME}.variant"] in LIQUIDS:  # no published velocities: how far the column's edges moved
        upstream, downstream = (d.series(run, params)[1] for d in (UPSTREAM, DOWNSTREAM))
        return {"dx_ui": float(upstream[-1] - upstream[0]), "dx_di": float(downstream[-1] - downstream[0])}
    published = published_in_sound_speeds()
    errors = {}
    for name, (lo, hi) in windows(params).items():
        series = UPSTREAM if name in ("V_ui", "V_j") else DOWNSTREAM
        times, values = series.series(run, params)
        velocity = fit_in(times, values, (lo, hi))
        errors[name] = velocity
        errors[f"rel_error_{name}"] = velocity / published[name]["computed"] - 1.0
    return {name: errors[name] for key in FITTED for name in (key, f"rel_error_{key}")}


def fit_in(times, values, window) -> float:
    """fit_velocity over ``window``; nan (logged) with fewer than two outputs inside it."""
    from tisph.analysis.shock_bubble import fit_velocity

    velocity = fit_velocity(times, values, window)
    if not math.isfinite(velocity):
        log.warning("fewer than two outputs in the window t = %.3g .. %.3g: no velocity", *window)
    return velocity


def on_output(ctx) -> None:
    """At each montage time: both fields of each run in the montage's region."""
    params = ctx.params
    if not params["run.frames"]:
        return
    montage = ctx.extra.setdefault(f"{NAME}_montage", {})
    tol = 1e-9 * max(1.0, ctx.time)
    due = [t for t in time_list(params, f"{NAME}.montage_times") if t <= ctx.time + tol and t not in montage]
    if not due:
        return
    from tisph.output.render import Renderer

    box = setup(params)["box"]
    window = (MONTAGE_X, (0.0, float(box[1])))
    images = {}
    for run in ctx.runs:
        renderers = ctx.outputs.renderers
        renderer = renderers.get(run.formulation)
        if renderer is None:
            renderer = renderers[run.formulation] = Renderer(run.sim)
        images[run.formulation] = {field: renderer.render(field, params["run.resolution"], window=window)
                                   for field in FIELD_LIMITS}
    for t in due:
        montage[t] = (ctx.time, images)


def finish(ctx) -> None:
    params = ctx.params
    p = setup(params)
    ctx.extra.setdefault("summary", {})[NAME] = {
        "variant": p["variant"], "t_hit": p["t_hit"], "t_pass": p["t_pass"], "t_clean": p["t_clean"],
        "time_unit_seconds": time_unit(), "interface_band_half_width": _band(params),
        "windows": {name: list(w) for name, w in windows(params).items()},
        "published_c0": {name: published_in_sound_speeds()[name] for name in FITTED},
        "published_m_per_s": {name: {"measured": PUBLISHED_VELOCITIES[name].measured,
                                     "computed": PUBLISHED_VELOCITIES[name].computed} for name in FITTED}}
    montage = ctx.extra.get(f"{NAME}_montage")
    if params["run.frames"] and montage:
        draw_montage(ctx.out / f"{NAME}_frames.png", montage, [run.formulation for run in ctx.runs],
                     window=(MONTAGE_X, (0.0, float(p["box"][1]))))


def draw_montage(path, montage: dict, formulations, *, window) -> None:
    """The montage: a column per time, for each formulation a row of density and one of material."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tisph.output.atomic import atomic_path

    times = sorted(montage)
    rows = [(f, field) for f in formulations for field in FIELD_LIMITS]
    (x0, x1), (y0, y1) = window
    aspect = (y1 - y0) / (x1 - x0)
    size = (3.0 * len(times), 3.0 * aspect * len(rows) + 0.6)
    fig, axes = plt.subplots(len(rows), len(times), figsize=size, squeeze=False)
    for c, t in enumerate(times):
        at, images = montage[t]
        for r, (formulation, field) in enumerate(rows):
            ax = axes[r][c]
            lo, hi = FIELD_LIMITS[field]
            ax.imshow(images[formulation][field], origin="lower", extent=(x0, x1, y0, y1), vmin=lo, vmax=hi,
                      cmap=FIELD_CMAPS[field], interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(f"t = {at:.2f} D/c0", fontsize=9)
            if c == 0:
                ax.set_ylabel(f"{formulation}\n{field}", fontsize=8)
    fig.tight_layout(h_pad=0.3, w_pad=0.3)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def _p_inf(variant: str) -> float:
    """The cylinder's p_inf: a liquid's (tisph.ics.shock_bubble.LIQUIDS), 0 for a gas."""
    return LIQUIDS.get(variant, {}).get("p_inf", 0.0)


def validate(params) -> None:
    variant = params[f"{NAME}.variant"]
    gamma = VARIANTS[variant][0]
    p_inf = _p_inf(variant)
    if params["eos1.p_inf"] != p_inf:
        raise ValueError(f"shock_bubble.variant = {variant} has p_inf {p_inf:.6g}, "
                         f"got eos1.p_inf = {params['eos1.p_inf']:.6g}")
    if params["eos.gamma"] != AIR_GAMMA:
        raise ValueError(f"the shock-bubble's air has gamma {AIR_GAMMA:g}, "
                         f"got eos.gamma = {params['eos.gamma']:g}")
    if params["eos1.gamma"] != gamma:
        raise ValueError(f"shock_bubble.variant = {params[f'{NAME}.variant']} has helium of gamma "
                         f"{gamma:.4g}, "
                         f"got eos1.gamma = {params['eos1.gamma']:.4g}")
    time_list(params, f"{NAME}.montage_times")


def derive(params) -> None:
    """eos1.gamma and eos1.p_inf from the variant, where the user gave none."""
    variant = params[f"{NAME}.variant"]
    if params.source("eos1.gamma") in ("default", "scene"):
        params.set("eos1.gamma", VARIANTS[variant][0], source="scene")
    if params.source("eos1.p_inf") in ("default", "scene"):
        params.set("eos1.p_inf", _p_inf(variant), source="scene")


FRAMES = Frames(field=lambda params: params[f"{NAME}.field"],
                limits=lambda params: FIELD_LIMITS[params[f"{NAME}.field"]],
                cmap=lambda params: FIELD_CMAPS[params[f"{NAME}.field"]],
                label=lambda params: params[f"{NAME}.field"], stack="column",
                lines=lambda run, params: [f"t = {run.sim.time:.2f} D/c0", f"{run.formulation} SPH"])

SCENE = Scene(
    name=NAME,
    description="A Mach 1.22 shock in air onto a helium cylinder (Haas & Sturtevant 1987, Quirk & Karni "
                "1996), periodic 9.5 D x 1.78 D box; the interfaces' velocities against the published ones.",
    dim=lambda params: 2, defaults={
        "run.n": 36, "run.t_end": 1.8, "run.output_dt": 0.05, "run.resolution": 768,
        f"{NAME}.variant": Param("quirk-karni", "the cylinder: quirk-karni, helium (gamma 1.648, 0.182 of "
                                                "the air's density); pure (5/3, 0.138); water, a stiffened "
                                                "gas (4.4, 833) hit by Mach 1.47", choices=tuple(VARIANTS)),
        f"{NAME}.field": Param("density", "field of the frames: density or material",
                               choices=tuple(FIELD_LIMITS), option="--field"),
        f"{NAME}.montage_times": Param("0.3,0.6,0.9,1.8", "times of DIR/shock_bubble_frames.png (D / c0), "
                                                          "comma-separated")},
    # material 1 a stiffened gas whose p_inf is 0 for the gases (then an ideal gas, tisph.numerics.eos)
    materials=(IdealGas(AIR_GAMMA), StiffenedGas(VARIANTS["quirk-karni"][0], 0.0)),
    diagnostics=(UPSTREAM, DOWNSTREAM), frames=FRAMES,
    build=build, evaluate=evaluate, validate=validate, derive=derive, on_output=on_output, finish=finish,
    outputs=(f"{NAME}_frames.png",))

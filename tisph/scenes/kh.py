"""Kelvin-Helmholtz instability in the periodic unit box: ``python -m tisph.apps.kh``.

Initial state (:func:`tisph.ics.kh.kh_initial_state`, whose docstring says how equal-mass
particles reproduce the profile): McNally, Lyra & Passy 2012 (ApJS 201, 18), eqs. (1)-(5):
gamma 5/3, P = 2.5, rho 1 (outer layers, vx = +0.5) and 2 (middle stripe, vx = -0.5), joined by
piecewise-exponential ramps of width L = 0.025, seed vy = 0.01 sin(4 pi x).
``--set kh.variant=sharp`` gives the same layers with step interfaces and a seed localised on
them.  ``--n`` is the number of particles per unit length in the low-density layer.
``--set kh.dim=3`` extrudes either variant along z into a periodic slab of ``kh.thickness``
light-layer supports (:func:`tisph.ics.kh_slab.kh_slab_state`; docs/kh.md): M over the slab,
the z-averaged density against the 2D grid reference, frames of the mid-plane slice and the
z-projection.

Diagnostic: the McNally mode amplitude M(t) (their eqs. 6-9, :mod:`tisph.analysis.kh_amplitude`)
at every output time, with V_i = m_i / rho_i and the formulation's rho_i (store.rho: sum_j m_j Wbar_ij
for standard SPH, sum_j m_j W(r_ij, H_i) for energy and standard-gradh, m q / U, Makino 2010 eq. 17,
for energy-seed, whose V_i is then U/q).  DIR/amplitude.csv has the header
``t,<formulation>[,<formulation>]`` (one column per run; ``--compare`` gives
``t,standard,energy``), DIR/amplitude.png plots it.  Errors in summary.json:

* ``M_t1.5`` = M(1.5); for the smoothed set-up also ``rel_error_M_t1.5`` = |M(1.5) / 0.148 - 1|
  against the converged reference of McNally et al.;
* ``growth_rate``, the e-folding rate of M over its exponential phase (a least-squares fit of
  ln M up to M = ``kh.growth_end``, :func:`tisph.analysis.kh_amplitude.growth_rate`), and
  ``growth_rate_vs_sheet``, its ratio
  to the incompressible vortex-sheet rate k |v1 - v2| sqrt(rho1 rho2) / (rho1 + rho2) of the
  seeded mode (Chandrasekhar 1961; 5.92 for the default layers), an upper bound: an interface
  of finite thickness (the smoothed layers, or a step smoothed over the kernel) and
  compressibility grow more slowly;
* with ``--reference FILE`` (CSV ``t,amplitude``): ``ref_rel_error_M_t<T>`` = |M(T) / M_ref(T) - 1|
  at the times ``kh.reference_times`` (1.0, 1.5, 2.0) and ``ref_log_rms``, the RMS of
  log(M / M_ref) over the run's output times inside the reference's range.

M at a time between outputs is interpolated linearly in log M (the outputs fall on 1.0, 1.5, 2.0
by default, where it is exact).  A figure whose time the run did not reach is left out.

Frames: an SPH-interpolated image (:class:`tisph.output.render.Renderer`) of ``kh.field`` (density by
default, with fixed linear limits 0.9 - 2.1) at every output, the time and formulation written
on it, a colour bar at the right; ``--compare`` runs standard and energy SPH from the same
initial state and shows them side by side.

Numerics chosen for this scene (KH is unforgiving of particle noise, McNally et al. 2012):
Wendland C4 kernel at eta = 2.0 (H = 2 eta V^(1/2), mean neighbour number 4 pi eta^2 = 50),
linearly exact gradients (``sph.gradient = linear``, Garcia-Senz et al. 2012) and viscosity
on velocities reconstructed to pair midpoints (``sph.reconstruct = linear``), the
Morris & Monaghan (1997) viscosity switch (alpha_i between 0.1 and 0.8) times the Balsara switch,
the hexagonal-row lattice of :mod:`tisph.ics.kh` (docs/kh.md).  The cubic spline at about 18
neighbours gives velocity noise that swamps the 0.01 seed.
"""
from __future__ import annotations

import logging
import math

import numpy as np

from tisph.analysis.kh_amplitude import (
    GROWTH_END_AMPLITUDE,
    MCNALLY_REFERENCE_M15,
    growth_rate,
    load_reference_csv,
    log_rms,
    mode_amplitude,
    relative_error,
    vortex_sheet_growth_rate,
)
from tisph.ics.kh import VARIANTS, kh_initial_state
from tisph.ics.kh_slab import LATTICES, kh_slab_state, slab
from tisph.params import Param
from tisph.scenes import grid_reference as _grid_reference
from tisph.scenes.base import Scene
from tisph.scenes.outputs import Diagnostic, Frames, time_in_series, time_list

log = logging.getLogger(__name__)

#: Time of the converged reference amplitude of McNally et al. 2012.
REFERENCE_TIME = 1.5

#: Wavenumber of the seeded mode, vy ~ sin(4 pi x) (McNally et al. 2012, eq. 5).
SEED_WAVENUMBER = 4.0 * math.pi

#: Fixed colour limits per field for the whole run (linear), used unless kh.vmin/kh.vmax are set.
FIELD_LIMITS = {"density": (0.9, 2.1), "pressure": (2.3, 2.7), "u": (1.7, 4.0), "speed": (0.0, 0.8),
                "vx": (-0.6, 0.6), "vy": (-0.3, 0.3)}
FIELD_LABELS = {"density": "density", "pressure": "pressure", "u": "specific energy u",
                "speed": "|v|", "vx": "vx", "vy": "vy"}


# -- initial state ---------------------------------------------------------------------------

#: The parameters a grid reference depends on (the rest are numerics of the particles).
REFERENCE_KEYS = ("kh.variant", "eos.gamma", "kh.pressure", "kh.rho1", "kh.rho2", "kh.v1", "kh.v2",
                  "kh.smoothing", "kh.amplitude", "kh.sharp_seed_width")


def _flow(params) -> dict:
    """The layers and the seed (:func:`tisph.ics.kh.kh_flow`'s keywords) of the scene's parameters."""
    return {name: params[f"kh.{name}"] for name in ("variant", "rho1", "rho2", "v1", "v2", "smoothing",
                                                     "amplitude", "sharp_seed_width")}


#: Default ``--n`` per dimension (3D: the slab at n = 32 has 17,536 particles, 250 neighbours each).
DEFAULT_N = {2: 64, 3: 32}

#: Default frame width in pixels per dimension: a 3D frame's slice and z-projection cost 4.4 s at
#: 512 pixels for the slab at n = 32 (81 frames of both formulations: half the run's wall time).
DEFAULT_RESOLUTION = {2: 512, 3: 256}

#: Default neighbour-grid cell width / median support per dimension.
DEFAULT_CELL_FRACTION = {2: 1.0, 3: 0.5}


def slab_geometry(params):
    """3D: the periodic slab (:func:`tisph.ics.kh_slab.slab`) of the run's n, kh.thickness and eta."""
    return slab(params["run.n"], params["kh.thickness"], params["sph.eta"], params["kh.lattice"],
                name="kh.thickness")


def build(params):
    if params["kh.dim"] == 3:
        return kh_slab_state(params["run.n"], thickness=params["kh.thickness"], gamma=params["eos.gamma"],
                             pressure=params["kh.pressure"], eta=params["sph.eta"],
                             lattice=params["kh.lattice"], **_flow(params))
    return kh_initial_state(params["run.n"], gamma=params["eos.gamma"], pressure=params["kh.pressure"],
                            eta=params["sph.eta"], lattice=params["kh.lattice"], **_flow(params))


def compute_grid_reference(params, cells: int, progress=None):
    """The scene's set-up on ``cells`` x ``cells`` cells with pyro (tisph.analysis.pyro_reference)."""
    from tisph.analysis.pyro_reference import kh_reference

    recorded = {key: params[key] for key in REFERENCE_KEYS + ("run.t_end", "run.output_dt")}
    return kh_reference(_flow(params), cells, gamma=params["eos.gamma"], pressure=params["kh.pressure"],
                        t_end=params["run.t_end"], output_dt=params["run.output_dt"], recorded=recorded,
                        progress=progress)


# -- the mode amplitude ------------------------------------------------------------------------

def run_amplitude(sim) -> float:
    """M of McNally et al. 2012 (eq. 9) of a run, with the formulation's volume element V_i = m_i / rho_i
    (rho from eq. 1 for standard SPH, sum_j m_j W(r_ij, H_i) for energy and standard-gradh, eq. 17 for
    energy-seed, so V_i = U_i / q_i only there)."""
    state = sim.state()
    rho = sim.derived()["rho"]
    return mode_amplitude(state.x[:, 0], state.x[:, 1], state.v[:, 1], state.m / rho)


def amplitude_at(times, amplitudes, t: float):
    """M at time ``t``, linear in log M between output times; None outside the series' range."""
    times = np.asarray(times, dtype=np.float64)
    amplitudes = np.asarray(amplitudes, dtype=np.float64)
    tol = 1e-9 * max(1.0, abs(t))
    t = time_in_series(times, t)
    if t is None:
        return None
    k = int(np.argmin(np.abs(times - t)))
    if abs(times[k] - t) <= tol or times.size == 1:
        return float(amplitudes[k])
    if np.any(amplitudes <= 0.0):
        return float(np.interp(t, times, amplitudes))
    return float(np.exp(np.interp(t, times, np.log(amplitudes))))


def reference_times(params) -> list:
    return time_list(params, "kh.reference_times")


def time_key(t: float) -> str:
    return f"t{t:g}"


def amplitude_errors(times, amplitudes, params, reference=None) -> dict:
    """The named error figures of one run's M(t) series (see the module docstring)."""
    errors = {}
    m15 = amplitude_at(times, amplitudes, REFERENCE_TIME)
    if m15 is not None:
        # the figure itself (the sharp variant has no reference)
        errors[f"M_{time_key(REFERENCE_TIME)}"] = m15
        if params["kh.variant"] == "mcnally":  # the converged amplitude is that of the smoothed set-up
            errors[f"rel_error_M_{time_key(REFERENCE_TIME)}"] = relative_error(m15, MCNALLY_REFERENCE_M15)
    rate = growth_rate(times, amplitudes, params["kh.growth_end"])
    if rate is not None:
        errors["growth_rate"] = rate
        sheet = sheet_growth_rate(params)
        if sheet > 0.0:  # layers without shear (kh.v1 = kh.v2) have no KH rate to compare with
            errors["growth_rate_vs_sheet"] = rate / sheet
    if reference is not None:
        ref_t, ref_m = reference
        for t in reference_times(params):
            m = amplitude_at(times, amplitudes, t)
            m_ref = amplitude_at(ref_t, ref_m, t)
            if m is not None and m_ref is not None:
                errors[f"ref_rel_error_M_{time_key(t)}"] = relative_error(m, m_ref)
        try:
            errors["ref_log_rms"] = log_rms(times, amplitudes, ref_t, ref_m)
        except ValueError as exc:
            log.warning("no log-RMS against the reference: %s", exc)
    return errors


def sheet_growth_rate(params) -> float:
    """The incompressible vortex-sheet rate of the seeded mode for the scene's layers, an upper
    bound of the measured growth rate (see the module docstring)."""
    return vortex_sheet_growth_rate(SEED_WAVENUMBER, params["kh.v1"] - params["kh.v2"],
                                    params["kh.rho1"], params["kh.rho2"])


def _reference(params):
    path = params["kh.reference"]
    return load_reference_csv(path) if path else None


def grid_reference(params):
    """The grid-code reference the run's fields are measured against (tisph/scenes/grid_reference.py),
    or None."""
    return _grid_reference.resolve(params, "kh", params["kh.variant"], REFERENCE_KEYS)


def _phases(params) -> tuple:
    return params["kh.rho1"], params["kh.rho2"]


def evaluate(run, params) -> dict:
    series = run.series.get("M", [])
    times = [t for t, _ in series]
    values = [m for _, m in series]
    errors = amplitude_errors(times, values, params, _reference(params))
    errors.update(_grid_reference.field_errors(run, grid_reference(params), amplitude="M"))
    return errors


def on_output(ctx) -> None:
    """At the grid reference's field times: each run's density-field L1 and mixed area."""
    params = ctx.params
    times = time_list(params, "kh.field_times")
    _grid_reference.record_fields(ctx, grid_reference(params), times, _phases(params))


# -- outputs ---------------------------------------------------------------------------------

def _limits(params):
    field = params["kh.field"]
    vmin, vmax = params["kh.vmin"], params["kh.vmax"]
    if vmin == vmax:
        return FIELD_LIMITS[field]
    return vmin, vmax


def _mark_references(ax, ctx) -> None:
    reference = _reference(ctx.params)
    if reference is not None:
        ax.semilogy(reference[0], reference[1], "k--", lw=1.0, label="reference")
    if ctx.params["kh.variant"] == "mcnally":  # the converged amplitude is that of the smoothed set-up
        ax.plot([REFERENCE_TIME], [MCNALLY_REFERENCE_M15], "k*", ms=9,
                label="McNally et al. 2012 (converged)")


AMPLITUDE = Diagnostic(
    "M", measure=lambda sim, params: run_amplitude(sim), label="mode amplitude M", csv="amplitude.csv",
    plot="amplitude.png", summary_key="amplitude", log_y=True, decorate=_mark_references,
    title=lambda ctx: (f"Kelvin-Helmholtz ({ctx.params['kh.variant']}), n = {ctx.params['run.n']}, "
                       f"N = {ctx.runs[0].sim.n}"))


def _column_limits(params):
    """3D: the z-projection's limits, those of the slice times L_z for the density (a column
    density), the same for the other fields (their averages along z)."""
    vmin, vmax = _limits(params)
    if params["kh.field"] != "density":
        return vmin, vmax
    lz = slab_geometry(params).lz
    return vmin * lz, vmax * lz


FRAMES = Frames(field=lambda params: params["kh.field"], limits=_limits,
                cmap=lambda params: params["kh.cmap"],
                label=lambda params: FIELD_LABELS[params["kh.field"]],
                colourbar=lambda params: params["kh.colourbar"],
                slice_z=lambda params: 0.5 * slab_geometry(params).lz, projection=_column_limits)


def finish(ctx) -> None:
    params = ctx.params
    at = {}
    for run in ctx.runs:
        times, values = AMPLITUDE.series(run, params)
        at[run.formulation] = {f"{t:g}": amplitude_at(times, values, t)
                               for t in sorted({1.0, REFERENCE_TIME, 2.0, *reference_times(params)})}
    extra = {"amplitude_at": at,
             "reference": {"M_t1.5": MCNALLY_REFERENCE_M15, "source": "McNally, Lyra & Passy 2012",
                           "file": params["kh.reference"] or None,
                           "growth_rate_vortex_sheet": sheet_growth_rate(params)},
             "grid_reference": _grid_reference.reference_summary(grid_reference(params), _phases(params),
                                                                 amplitude="M"),
             "density_pdf": _grid_reference.pdf_summary(ctx.runs, grid_reference(params), _phases(params)),
             "kh": {"variant": params["kh.variant"], "dim": params["kh.dim"],
                    "lattice": params["kh.lattice"],
                    "eta": params["sph.eta"], "alpha": params["sph.alpha"], "balsara": params["sph.balsara"]}}
    if params["kh.dim"] == 3:
        geometry = slab_geometry(params)
        extra["kh"]["slab"] = {"lz": geometry.lz, "spacings": geometry.layers, "supports": geometry.supports}
    ctx.extra.setdefault("summary", {}).update(extra)


def derive(params) -> None:
    """3D: the slab's run.n, run.resolution and sph.cell_fraction, where the user gave none (2D keeps
    the defaults)."""
    dim = params["kh.dim"]
    if dim == 2:
        return
    for key, value in (("run.n", DEFAULT_N[dim]), ("run.resolution", DEFAULT_RESOLUTION[dim]),
                       ("sph.cell_fraction", DEFAULT_CELL_FRACTION[dim])):
        if params.source(key) in ("default", "scene"):
            params.set(key, value, source="scene")


def validate(params) -> None:
    import matplotlib

    if params["kh.dim"] == 3:
        slab_geometry(params)  # a slab thinner than two supports
    elif params["kh.lattice"] == "fcc":
        raise ValueError("kh.lattice=fcc is a 3D lattice: the 2D box takes hexagonal or square")

    if params["kh.cmap"] not in matplotlib.colormaps:
        raise ValueError(f"unknown colour map kh.cmap={params['kh.cmap']!r}")
    if params["kh.vmin"] != params["kh.vmax"] and not params["kh.vmin"] < params["kh.vmax"]:
        raise ValueError(f"kh.vmin must be < kh.vmax, got {params['kh.vmin']} and {params['kh.vmax']}")
    reference_times(params)
    time_list(params, "kh.field_times")
    grid_reference(params)  # a file that cannot be read, or one for another set-up
    if params["kh.reference"]:
        try:
            load_reference_csv(params["kh.reference"])
        except FileNotFoundError as exc:
            raise ValueError(str(exc)) from None


SCENE = Scene(
    name="kh", description="Kelvin-Helmholtz instability (McNally, Lyra & Passy 2012), periodic unit box, "
                           "mode amplitude against the converged reference.",
    dim=lambda params: params["kh.dim"], defaults={
        "run.n": DEFAULT_N[2], "run.t_end": 2.0, "run.output_dt": 0.025, "run.fps": 20,
        "sph.kernel": "wendland_c4", "sph.eta": 2.0, "sph.alpha": 0.8, "sph.balsara": True,
        "sph.alpha_switch": True, "sph.alpha_min": 0.1, "sph.gradient": "linear", "sph.reconstruct": "linear",
        "kh.dim": Param(2, "dimension: 2 (the unit box) or 3 (the layers extruded along z into a periodic "
                           "slab; --n defaults to 32 there)", at_least=2, at_most=3),
        "kh.thickness": Param(2.2, "3D: the slab's thickness along z in support radii of the light layer at "
                                   "t = 0, rounded up to whole light-layer spacings (at least 2)", above=0.0),
        "kh.variant": Param("mcnally", "initial layers: mcnally (smoothed, McNally et al. 2012) or sharp "
                                       "(step interfaces)", choices=VARIANTS),
        "kh.lattice": Param("hexagonal", "particle lattice: hexagonal or square rows (3D: extruded along z), "
                                         "or fcc (3D: face-centred cubic)", choices=LATTICES),
        "kh.pressure": Param(2.5, "the uniform pressure", above=0.0),
        "kh.rho1": Param(1.0, "density of the outer layers", above=0.0),
        "kh.rho2": Param(2.0, "density of the middle layer", above=0.0),
        "kh.v1": Param(0.5, "x velocity of the outer layers", any_sign=True),
        "kh.v2": Param(-0.5, "x velocity of the middle layer", any_sign=True),
        "kh.smoothing": Param(0.025, "width L of the smoothed interfaces (mcnally)", above=0.0),
        "kh.amplitude": Param(0.01, "amplitude of the seed vy = amplitude sin(4 pi x)", any_sign=True),
        "kh.sharp_seed_width": Param(0.05, "sharp: width of the band around each interface where the seed "
                                           "acts", above=0.0),
        "kh.field": Param("density", "field of the frames: density, pressure, u, speed (|v|), vx, vy",
                          choices=tuple(FIELD_LIMITS), option="--field"),
        "kh.vmin": Param(0.0, "lower colour limit of the frames (vmin = vmax = 0: from the initial state)",
                         any_sign=True),
        "kh.vmax": Param(0.0, "upper colour limit of the frames", any_sign=True),
        "kh.cmap": Param("viridis", "colour map of the frames"),
        "kh.colourbar": Param(True, "draw a colour bar beside the frames"),
        "kh.reference": Param("", "CSV of a reference M(t), with the header t,amplitude, to compare with",
                              option="--reference FILE"),
        "kh.reference_times": Param("1.0,1.5,2.0", "times at which M is compared with the reference, "
                                                   "comma-separated"),
        "kh.grid_reference": Param(_grid_reference.AUTO, "grid-code reference of the density field: auto "
                                   "(the shipped one of the variant, docs/reference.md), none, or a file "
                                   "of tisph reference"),
        "kh.field_times": Param("1.0,1.5,2.0", "times at which the density field is measured against the "
                                               "grid reference (field_l1, mixed_area), comma-separated"),
        "kh.growth_end": Param(GROWTH_END_AMPLITUDE, "M at which the exponential phase that growth_rate fits "
                                                     "ends (it starts at 1.5 times M's early minimum; raise "
                                                     "it with kh.amplitude)", above=0.0)},
    build=build, evaluate=evaluate, validate=validate, finish=finish, on_output=on_output, derive=derive,
    diagnostics=(AMPLITUDE,), frames=FRAMES,
    cost_rows={"kh_3d": {"settings": {"kh.dim": 3}, "t_end": 0.25}})

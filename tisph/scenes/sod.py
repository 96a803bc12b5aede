"""Sod (1978) shock tube in a periodic 1D box: ``python -m tisph.apps.sod``.

Left state (rho, P, v) = (1, 1, 0) in [0, 1), right state (0.125, 0.1, 0) in [1, 2), gamma 1.4,
t = 0.2.  Errors: L1 of rho, P and v against the exact Riemann solution (Toro 2009, ch. 4) over
the window [0.5, 1.5] around the x = 1 interface, weighted by particle volume:
L1(f) = sum_i V_i |f_i - f_exact(x_i)| / sum_i V_i.

The functions take the scene's name (``scene``, the prefix of its keys) so that the two-gamma
tube (tisph.scenes.gamma_sod) is this scene with a material on each side.
"""
from __future__ import annotations

import math

import numpy as np

from tisph.analysis.riemann import RiemannState, exact_solution
from tisph.ics.tube import INTERFACE, two_state_tube
from tisph.params import Param
from tisph.scenes.base import Scene
from tisph.scenes.tube import particle_fields, tube_materials, write_profile_plot

WINDOW = (0.5, 1.5)
#: Sod's (1978) states (rho, v, P).
SOD_LEFT, SOD_RIGHT = RiemannState(1.0, 0.0, 1.0), RiemannState(0.125, 0.0, 0.1)


def state_parameters(scene: str, left: RiemannState = SOD_LEFT, right: RiemannState = SOD_RIGHT,
                     sides=("the left state", "the right state"), where=("x in [0, 1)", "x in [1, 2)"),
                     units=("", "", "")) -> dict:
    """The two states' declarations ``<scene>.rho_left`` ... ``<scene>.v_right``, Sod's by default;
    ``units`` the suffixes of the density's, pressure's and velocity's meanings."""
    out = {}
    for side, state, name, place in zip(("left", "right"), (left, right), sides, where):
        out[f"{scene}.rho_{side}"] = Param(state.rho, f"density of {name}, {place}{units[0]}", above=0.0)
        out[f"{scene}.p_{side}"] = Param(state.P, f"pressure of {name}{units[1]}", above=0.0)
        out[f"{scene}.v_{side}"] = Param(state.v, f"velocity of {name}{units[2]}", any_sign=True)
    return out


def states(params, scene: str = "sod") -> tuple:
    """The (left, right) RiemannStates of the scene's parameters."""
    def side(name):
        return RiemannState(params[f"{scene}.rho_{name}"], params[f"{scene}.v_{name}"],
                            params[f"{scene}.p_{name}"])

    return side("left"), side("right")


def riemann_materials(params) -> dict:
    """The solver's keywords: ``gamma`` for one gas, ``materials`` for a tube of two."""
    materials = tube_materials(params)
    return {"gamma": params["eos.gamma"]} if materials is None else {"materials": materials}


def build(params, scene: str = "sod"):
    left, right = states(params, scene)
    return two_state_tube(params["run.n"], rho_left=left.rho, p_left=left.P, v_left=left.v,
                          rho_right=right.rho, p_right=right.P, v_right=right.v,
                          gamma=params["eos.gamma"], eta=params["sph.eta"], materials=tube_materials(params))


def reference(params, scene: str = "sod"):
    """Exact solution around the x = 1 interface as fields of x, for the window and the plot."""
    left, right = states(params, scene)
    solver = riemann_materials(params)

    def fields(x, t):
        exact = exact_solution(np.asarray(x, dtype=np.float64), max(t, 0.0), INTERFACE, left, right, **solver)
        return {"rho": exact.rho, "P": exact.P, "v": exact.v, "u": exact.e}

    return fields


def l1_errors(x, fields, exact, window=WINDOW) -> dict:
    """Volume-weighted L1 errors of rho, P, v inside ``window``; NaN (null in summary.json) where a
    volume is not positive and finite (the state an unstable run stopped in), which weights nothing."""
    sel = (x >= window[0]) & (x <= window[1])
    vol = fields["volume"][sel]
    defined = bool(np.all(np.isfinite(vol)) and np.all(vol > 0.0))
    out = {}
    for name in ("rho", "P", "v"):
        out[f"L1_{name}"] = float(np.sum(vol * np.abs(fields[name][sel] - exact[name][sel])) / np.sum(vol)) \
            if defined else math.nan
    return out


def evaluate(run, params, scene: str = "sod") -> dict:
    x, fields = particle_fields(run.sim)
    exact = reference(params, scene)(x, run.sim.time)
    return l1_errors(x, fields, exact)


def finish(ctx, scene: str = "sod", title: str = "Sod shock tube"):
    write_profile_plot(ctx, reference(ctx.params, scene), title)


SCENE = Scene(
    name="sod",
    description="Sod (1978) shock tube, periodic 1D box [0, 2), errors against the exact Riemann solution.",
    dim=lambda params: 1, defaults={
        "run.n": 400, "run.t_end": 0.2, "run.output_dt": 0.2, "eos.gamma": 1.4, **state_parameters("sod")},
    build=build, evaluate=evaluate, finish=finish, outputs=("profile.png",))

"""The water-air shock tube: ``python -m tisph.apps.water_air``.

Saurel & Abgrall's (1999, J. Comput. Phys. 150, 425, sec. 5.2) and Abgrall & Karni's (2001,
J. Comput. Phys. 169, 594) water-air tube in SI units: water, a stiffened gas of gamma 4.4 and
p_inf 6e8 Pa (material 0, ``eos.gamma``, ``eos.p_inf``), at rho 1000 kg/m^3 and P 1e9 Pa, against
air, an ideal gas of gamma 1.4 (material 1, ``eos1.gamma``), at rho 50 kg/m^3 and P 1e5 Pa, both
at rest, t = 2.4e-4 s.  Their tube is x in [0, 1] m with the interface at 0.7 m; here it is the
window [0.7, 1.7] of the periodic box [0, 2) m, water in [0, 1.4) and air in [1.4, 2), so that
the mirror problem at x = 0 stays outside the window until t_end (its rarefaction meets the
tube's at x = 0.7 only at 2.6e-4 s).

Particles: ``run.n`` per metre in both gases (``tisph.ics.tube``, lattice "spacing"), each
side's mass from its density, so the volumes are equal across the contact and the masses jump by
the density ratio, 20 (docs/materials.md, "A liquid among gases", on the choice).  Errors against
the exact two-material Riemann solution (tisph.analysis.riemann, Toro 2009 ch. 4 with a
stiffened gas, Saurel & Abgrall 1999): ``L1_rho`` and ``L1_P``, the volume-weighted L1 over the
window divided by the water's initial rho and P, and the positions of the rarefaction's head
(where P has fallen by 5% of P_water - P*), the contact (between the last water particle and the
first air one) and the shock (where P is halfway between P* and P_air), each as ``x_<wave>``
with ``rel_error_<wave>`` = (x - x_exact) / (x_exact - x_I), its error over the distance the wave
has travelled from the interface x_I.
"""
from __future__ import annotations

import numpy as np

from tisph.analysis.riemann import RiemannState, exact_solution, solve_star
from tisph.ics.tube import two_state_tube
from tisph.numerics.eos import IdealGas, StiffenedGas
from tisph.scenes import sod
from tisph.scenes.base import Scene
from tisph.scenes.tube import particle_fields, tube_materials, write_profile_plot

NAME = "water_air"
INTERFACE = 1.4  # m: the tube's interface at 0.7 m, shifted by the window's start
WINDOW = (0.7, 1.7)
#: The fraction of the rarefaction's pressure drop at which its head is located.
HEAD_DROP = 0.05
WATER, AIR = StiffenedGas(4.4, 6.0e8), IdealGas(1.4)


def state_parameters() -> dict:
    return sod.state_parameters(NAME, RiemannState(1000.0, 0.0, 1.0e9), RiemannState(50.0, 0.0, 1.0e5),
                                sides=("the water", "the air"), where=("x in [0, 1.4) m", "x in [1.4, 2) m"),
                                units=(" (kg/m^3)", " (Pa)", " (m/s)"))


def build(params):
    left, right = sod.states(params, NAME)
    return two_state_tube(params["run.n"], rho_left=left.rho, p_left=left.P, v_left=left.v,
                          rho_right=right.rho, p_right=right.P, v_right=right.v, gamma=params["eos.gamma"],
                          eta=params["sph.eta"], materials=tube_materials(params), interface=INTERFACE,
                          lattice="spacing")


def reference(params):
    """The exact solution around the x = 1.4 m interface as fields of x and t."""
    left, right = sod.states(params, NAME)
    materials = tube_materials(params)

    def fields(x, t):
        exact = exact_solution(np.asarray(x, dtype=np.float64), max(t, 0.0), INTERFACE, left, right,
                               materials=materials)
        return {"rho": exact.rho, "P": exact.P, "v": exact.v, "u": exact.e}

    return fields


def crossing(x, values, level: float, from_right: bool) -> float:
    """The first x, scanning from the right (or the left), where ``values`` crosses ``level``,
    linearly interpolated between the two samples around it; nan where it never does."""
    order = np.argsort(x)
    x, values = np.asarray(x)[order], np.asarray(values)[order]
    above = values > level
    edges = np.nonzero(above[1:] != above[:-1])[0]
    if edges.size == 0:
        return float("nan")
    k = edges[-1] if from_right else edges[0]
    x0, x1, v0, v1 = x[k], x[k + 1], values[k], values[k + 1]
    return float(x0 + (level - v0) * (x1 - x0) / (v1 - v0))


def wave_levels(left: RiemannState, right: RiemannState, p_star: float) -> tuple:
    """The pressures that locate the rarefaction's head and the shock (module docstring)."""
    return left.P - HEAD_DROP * (left.P - p_star), 0.5 * (p_star + right.P)


def wave_positions(x, P, material, left: RiemannState, right: RiemannState, p_star: float) -> dict:
    """x of the rarefaction's head, the contact and the shock (module docstring) inside WINDOW."""
    inside = (x >= WINDOW[0]) & (x <= WINDOW[1])
    x, P, material = x[inside], P[inside], material[inside]
    head_level, shock_level = wave_levels(left, right, p_star)
    last_water = np.max(x[material == 0])
    first_air = np.min(x[(material == 1) & (x > last_water)], initial=np.inf)
    return {"head": crossing(x, P, head_level, from_right=False), "contact": 0.5 * (last_water + first_air),
            "shock": crossing(x, P, shock_level, from_right=True)}


def evaluate(run, params) -> dict:
    x, fields = particle_fields(run.sim)
    left, right = sod.states(params, NAME)
    t = run.sim.time
    exact_fn = reference(params)
    errors = sod.l1_errors(x, fields, exact_fn(x, t), WINDOW)
    errors["L1_rho"] /= left.rho
    errors["L1_P"] /= left.P
    p_star, v_star = solve_star(left, right, materials=tube_materials(params))
    found = wave_positions(x, fields["P"], fields["material"], left, right, p_star)
    fine = np.linspace(*WINDOW, 200001)
    exact_P = exact_fn(fine, t)["P"]
    head_level, shock_level = wave_levels(left, right, p_star)
    expected = {"head": crossing(fine, exact_P, head_level, from_right=False),
                "contact": INTERFACE + v_star * t,
                "shock": crossing(fine, exact_P, shock_level, from_right=True)}
    for wave, position in found.items():
        errors[f"x_{wave}"] = position
        errors[f"rel_error_{wave}"] = (position - expected[wave]) / (expected[wave] - INTERFACE)
    errors["min_P"] = float(np.min(fields["P"]))
    return errors


def finish(ctx):
    exact = reference(ctx.params)

    def in_window(x, t):  # the exact solution of the x = 1.4 m interface holds inside WINDOW only
        outside = (x < WINDOW[0]) | (x > WINDOW[1])
        return {name: np.where(outside, np.nan, values) for name, values in exact(x, t).items()}

    write_profile_plot(ctx, in_window, "water | air (stiffened gas | ideal gas), exact in [0.7, 1.7] m")


SCENE = Scene(
    name=NAME,
    description="The water-air shock tube (Saurel & Abgrall 1999): water, a stiffened gas, at 1e9 Pa against "
                "air at 1e5 Pa, SI units, against the exact two-material Riemann solution.",
    dim=lambda params: 1, defaults={
        # the seed's weight: the waves within 1% at n = 500, where the pressure weight's liquid, slow to
        # stiffen at low P, runs them 3 - 6% ahead (docs/materials.md)
        "run.n": 500, "run.t_end": 2.4e-4, "run.output_dt": 2.4e-4, "sph.weight": "energy",
        **state_parameters()},
    materials=(WATER, AIR),
    build=build, evaluate=evaluate, finish=finish, outputs=("profile.png",))

"""The shock-bubble interaction in 2D: a Mach 1.22 planar shock in air reaching a cylinder of helium.

Haas & Sturtevant (1987, J. Fluid Mech. 181, 41) sent a Mach 1.22 shock through air at a
cylinder of helium 50 mm across in an 89 mm test section; Quirk & Karni (1996, J. Fluid Mech.
318, 129) computed it with the helium contaminated by air, an ideal gas of gamma = 1.648 whose
density is 0.182 times the air's at the same pressure and temperature (the ``variant``
"quirk-karni", the default).  The variant "pure" is pure helium: gamma = 5/3 and the ratio of
the molar masses 4.0026 / 28.96 = 0.138.  The air is material 0 (gamma = 1.4), the helium
material 1; the published velocities and the interfaces' positions are
:mod:`tisph.analysis.shock_bubble`.

**Units.**  Lengths in the cylinder's diameter D, densities in the pre-shock air's, velocities
in its sound speed c0 (so its pressure is P0 = 1 / 1.4), times in D / c0 (145 microseconds for
the experiment's D = 50 mm and c0 = 344 m/s).  The helium is at rest in pressure and temperature
equilibrium with the air ahead of the shock (P0, rho = the variant's density ratio); behind the
shock the air has the normal-shock state of :func:`tisph.analysis.shock_bubble.normal_shock`
(rho 1.3764, P = 1.5698 P0, v = 0.3336 along +x, the shock moving at S = 1.22).

**Box** (defaults in brackets, in D).  x along the shock's motion, y across; the box is periodic
in both.  The cylinder's upstream edge lies ``upstream`` [3.5] from x = 0, its downstream edge
``downstream`` [5] from x = L, so L = upstream + 1 + downstream [9.5]; its centre is on the
box's middle row y = W / 2, with W = ``width`` [1.78, the test section's 89 mm over the 50 mm
cylinder].  Because the initial state is symmetric about y = W / 2, periodic images in y are the
mirror images of the tube's inviscid walls at y = 0 and W: the box is the shock tube.  The shock
starts ``gap`` [0.1] upstream of the cylinder, reaches it at t_hit = gap / S [0.082] and leaves
it (the incident shock passing its downstream edge) at t_pass = (gap + 1) / S [0.902].  The
periodic x faces join the shocked air at x = 0 to the air at rest at x = L, a Riemann problem
whose two rarefactions run back towards the cylinder: the one in the shocked air with its head
at v1 + c1 = 1.402, the one in the air at rest at c0 = 1.  They reach the cylinder's initial
edges no sooner than ``t_clean`` = min(upstream / (v1 + c1), downstream / (2 c0)) [2.50], where
the factor 2 allows for the downstream interface moving towards its rarefaction (at most c0);
up to t_clean the run is the experiment's flow.

**Particles** have equal masses m.  ``n`` is the number of particles per unit length of the
pre-shock air: its lattice has round(n W) rows and round(n (L - x_shock)) columns over
[x_shock, L); the shocked air keeps the same rows and has its columns closer by the compression
rho1 / rho0 (as the shock compresses it: along x only), round over [0, x_shock); the helium is
a cubic lattice centred on the cylinder's centre with m / rho_helium per particle (as the blob
test's cloud, :mod:`tisph.ics.blob`), the air's points inside the cylinder removed.  u comes
from each material's equation of state (tisph.numerics.eos), h = 2 eta V^(1/2) with V = m / rho
of the particle's region.  ``extra["phase"]`` is the material id (1 in the helium).

**A water column** (the ``variant`` "water", :data:`LIQUIDS`): the cylinder is water, a stiffened
gas, 833 times as dense as the air, hit by a Mach 1.47 shock, after the experiment of Igra &
Takayama (2001, Rep. Inst. Fluid Sci. Tohoku Univ. 13, 19) as Meng & Colonius (2015, Shock
Waves 25, 399) computed it.  Its particles sit on the air's lattice spacing (a lattice per material: equal
masses would put 29 water spacings in one of the air's) with the mass rho_water dx dy each.
"""
from __future__ import annotations

import logging
import math
import numbers
from typing import Optional

import numpy as np

from tisph.analysis.shock_bubble import AIR_GAMMA, SHOCK_MACH, normal_shock
from tisph.ics.blob import ball_lattice
from tisph.ics.lattice import cubic_lattice
from tisph.numerics.eos import IdealGas, StiffenedGas
from tisph.numerics.state import ParticleState, support_radius

log = logging.getLogger(__name__)

AIR = 0
HELIUM = 1
#: The bubble gases: (gamma, density ratio to the air at the same pressure and temperature).
VARIANTS = {
    "quirk-karni": (1.648, 0.182),  # helium with air in it, Quirk & Karni (1996)
    "pure": (5.0 / 3.0, 4.0026 / 28.96),  # pure helium: the ratio of the molar masses
    "water": (4.4, 1000.0 / 1.2),  # a water column (LIQUIDS), on the air's lattice spacing
}
RADIUS = 0.5
#: The cylinders of a liquid, a stiffened gas (tisph.numerics.eos.StiffenedGas) whose gamma and
#: density ratio VARIANTS holds: p_inf in the units of the module docstring (rho0 c0^2 =
#: 1.4 x 101325 Pa for air at 1 atm), the shock's Mach number.  Water: gamma 4.4, p_inf 6e8 Pa
#: (Saurel & Abgrall 1999), 1000 kg/m^3 against air's 1.2, hit by Mach 1.47 (Igra & Takayama 2001).
LIQUIDS = {"water": {"p_inf": 6.0e8 / (1.4 * 101325.0), "mach": 1.47}}


def shock_bubble_parameters(*, variant: str = "quirk-karni", mach: Optional[float] = None,
                            upstream: float = 3.5, downstream: float = 5.0, width: float = 1.78,
                            gap: float = 0.1) -> dict:
    """The set-up of the module docstring: ``box`` (2,), ``centre`` (2,), ``radius`` (1/2),
    ``x_shock``, ``materials`` (air, helium as tisph.numerics.eos.IdealGas), ``rho_air``,
    ``P0``, ``rho_helium``, ``shocked`` (:func:`tisph.analysis.shock_bubble.normal_shock`),
    ``shock_speed``, ``t_hit``, ``t_pass``, ``t_clean``, ``variant``."""
    if variant not in VARIANTS:
        raise ValueError(f"unknown shock-bubble variant {variant!r} (choose from {', '.join(VARIANTS)})")
    for name, value in (("upstream", upstream), ("downstream", downstream), ("gap", gap)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a positive length (in cylinder diameters), got {name}={value}")
    if not gap < upstream:
        raise ValueError(f"the shock must start inside the box: need gap < upstream, got gap={gap}, "
                         f"upstream={upstream}")
    if not (math.isfinite(width) and width > 1.0):
        raise ValueError(f"the box must be wider than the cylinder: need width > 1, got width={width}")
    gamma_helium, density_ratio = VARIANTS[variant]
    liquid = LIQUIDS.get(variant)
    if mach is None:
        mach = liquid["mach"] if liquid else SHOCK_MACH
    bubble = StiffenedGas(gamma_helium, liquid["p_inf"]) if liquid else IdealGas(gamma_helium)
    shocked = normal_shock(mach, AIR_GAMMA)
    length = upstream + 2.0 * RADIUS + downstream
    centre = np.array([upstream + RADIUS, 0.5 * width])
    speed = shocked["shock_speed"]
    t_clean = min(upstream / (shocked["v"] + shocked["c1"]), downstream / (2.0 * shocked["c0"]))
    return {"variant": variant, "box": np.array([length, width]), "centre": centre, "radius": RADIUS,
            "x_shock": upstream - gap, "materials": (IdealGas(AIR_GAMMA), bubble),
            "lattice": "spacing" if liquid else "mass",
            "rho_air": shocked["rho0"], "P0": shocked["P0"], "rho_helium": density_ratio * shocked["rho0"],
            "shocked": shocked, "shock_speed": speed, "t_hit": gap / speed,
            "t_pass": (gap + 2.0 * RADIUS) / speed, "t_clean": t_clean}


def in_bubble(points, p: dict) -> np.ndarray:
    """Whether ``points`` (N, 2) lie inside the cylinder of the set-up ``p``."""
    offset = np.asarray(points, dtype=np.float64) - p["centre"]
    return np.sum(offset * offset, axis=1) < p["radius"] ** 2


def shock_bubble_initial_state(n: float, *, eta: float = 1.2, **parameters) -> ParticleState:
    """Equal-mass particles of the shock-bubble interaction (module docstring).

    ``n`` is the number of particles per unit length of the pre-shock air (> 0); the other
    keywords are :func:`shock_bubble_parameters`'.  ``material`` is 0 in the air, 1 in the
    helium.
    """
    if isinstance(n, bool) or not (isinstance(n, numbers.Real) and math.isfinite(n) and n > 0):
        raise ValueError(f"n (particles per unit length of the pre-shock air) must be positive, got n={n}")
    p = shock_bubble_parameters(**parameters)
    length, width = p["box"]
    x_shock, shocked = p["x_shock"], p["shocked"]
    compression = shocked["rho"] / p["rho_air"]

    rows = max(1, int(round(n * width)))
    columns = max(1, int(round(n * (length - x_shock))))
    dx, dy = (length - x_shock) / columns, width / rows
    shocked_columns = max(1, int(round(compression * x_shock / dx)))
    air = cubic_lattice([columns, rows], [x_shock, 0.0], [length, width])
    air = air[~in_bubble(air, p)]
    behind = cubic_lattice([shocked_columns, rows], [0.0, 0.0], [x_shock, width])
    mass = p["rho_air"] * dx * dy
    # the bubble's particle volume: equal masses, or a liquid's on the air's spacing
    bubble_volume = dx * dy if p["lattice"] == "spacing" else mass / p["rho_helium"]
    helium = ball_lattice(bubble_volume, p["centre"], p["radius"])
    helium = helium[in_bubble(helium, p)]
    if len(helium) == 0:
        raise ValueError(f"n={n} is too coarse: the cylinder holds no particle")

    counts = (len(behind), len(air), len(helium))
    volumes = (x_shock * dy / shocked_columns, dx * dy, bubble_volume)
    densities = (shocked["rho"], p["rho_air"], p["rho_helium"])
    pressures = (shocked["P"], p["P0"], p["P0"])
    gases = p["materials"]
    material = np.repeat(np.array([AIR, AIR, HELIUM], dtype=np.int32), counts)
    u = np.concatenate([np.full(k, gases[mat].internal_energy(rho, P))
                        for k, mat, rho, P in zip(counts, (AIR, AIR, HELIUM), densities, pressures)])
    v = np.zeros((sum(counts), 2))
    v[:counts[0], 0] = shocked["v"]
    volume = np.repeat(np.array(volumes), counts)
    m = np.full(len(v), mass)
    if p["lattice"] == "spacing":
        m[counts[0] + counts[1]:] = p["rho_helium"] * bubble_volume
    log.info("shock-bubble (%s, n=%g): %d shocked air + %d air + %d helium particles; "
             "lattice densities %.4g, %.4g, %.4g (exact %.4g, %.4g, %.4g)", p["variant"], n, *counts,
             *(m[k] / vol for k, vol in zip(np.cumsum(counts) - 1, volumes)), *densities)
    return ParticleState(x=np.concatenate([behind, air, helium]), v=v, m=m, u=u,
                         h=support_radius(volume, eta, 2), box=p["box"], material=material,
                         extra={"phase": material.astype(np.int8)}, volume=m / np.repeat(densities, counts))

"""1D periodic two-state initial conditions (shock tube, contact discontinuity), numpy.

The periodic box [0, 2) holds the left state in [0, 1) and the right state in [1, 2) (or the
left in [0, x_I) and the right in [x_I, 2), ``interface`` x_I), so the interface at x = 1 is the
usual left|right problem and the one at x = 0 (= 2) its mirror image.  Equal-mass particles on a
uniform lattice in each half: ``n`` particles per unit length in the left half,
``round(n rho_R / rho_L)`` in the right half (the particle mass is 1/n x rho_L; the right density
is therefore rho_R up to the rounding of that count, which is reported); or, with ``lattice =
"spacing"``, ``n`` per unit length on both sides and each side's mass from its density.  The
state carries each particle's volume m / rho.

With ``materials`` (a pair of equations of state, tisph.numerics.eos) the left half is material
0 and the right half material 1, each particle's u from its own material's u(rho, P), and the
state carries the material ids; without, both halves are the one ideal gas of ``gamma``.
"""
from __future__ import annotations

import logging
from typing import Optional

import numpy as np

from tisph.numerics.state import ParticleState, support_radius

log = logging.getLogger(__name__)

BOX_LENGTH = 2.0
INTERFACE = 1.0


def two_state_tube(n: int, *, rho_left: float, p_left: float, v_left: float, rho_right: float,
                   p_right: float, v_right: float, gamma: float, eta: float,
                   materials: Optional[tuple] = None, interface: float = INTERFACE,
                   lattice: str = "mass") -> ParticleState:
    """Particles for a periodic two-state tube (see module docstring): the left state in
    [0, interface), the right in [interface, 2); ``lattice`` "mass", equal masses (``n`` per unit
    length on the left), or "spacing", ``n`` per unit length on both sides, each side's mass from
    its density (a lattice per material: a liquid against a gas, docs/materials.md)."""
    if int(n) != n or n <= 0:
        raise ValueError(f"n must be a positive integer, got {n}")
    if gamma <= 1.0:
        raise ValueError(f"gamma must be > 1, got {gamma}")
    for name, value in (("rho_left", rho_left), ("rho_right", rho_right)):
        if not value > 0:
            raise ValueError(f"{name} must be > 0, got {value}")
    for name, value in (("p_left", p_left), ("p_right", p_right)):
        if not value > 0:
            raise ValueError(f"{name} must be > 0, got {value}")
    if lattice not in ("mass", "spacing"):
        raise ValueError(f"lattice must be 'mass' or 'spacing', got {lattice!r}")
    if not 0.0 < interface < BOX_LENGTH:
        raise ValueError(f"interface must be inside (0, {BOX_LENGTH:g}), got {interface}")
    # particles per unit length on each side and the left side's mass
    per_left, mass = int(n), rho_left / int(n)
    per_right = int(n) if lattice == "spacing" else int(n) * rho_right / rho_left
    n_left = max(1, int(round(per_left * interface)))
    n_right = max(1, int(round(per_right * (BOX_LENGTH - interface))))
    # (k + 1/2) / count times the side's length (1 for the default tube: these positions exactly)
    x_left = (np.arange(n_left) + 0.5) / n_left * interface
    x_right = interface + (np.arange(n_right) + 0.5) / n_right * (BOX_LENGTH - interface)
    mass_right = rho_right * (BOX_LENGTH - interface) / n_right if lattice == "spacing" else mass
    rho_right_actual = mass_right * n_right / (BOX_LENGTH - interface)
    if abs(rho_right_actual / rho_right - 1) > 1e-12:
        log.warning("right density %.6g (asked %.6g): n x rho_right / rho_left is not a whole number",
                    rho_right_actual, rho_right)
    x = np.concatenate([x_left, x_right])[:, None]
    rho = np.concatenate([np.full(n_left, rho_left), np.full(n_right, rho_right_actual)])
    P = np.concatenate([np.full(n_left, p_left), np.full(n_right, p_right)])
    v = np.concatenate([np.full(n_left, v_left), np.full(n_right, v_right)])[:, None]
    material = None
    if materials is None:
        u = P / ((gamma - 1.0) * rho)
    else:
        if len(materials) != 2:
            raise ValueError(f"a two-state tube takes a (left, right) pair of materials, "
                             f"got {len(materials)}")
        material = np.concatenate([np.zeros(n_left, np.int32), np.ones(n_right, np.int32)])
        u = np.concatenate([materials[0].internal_energy(rho[:n_left], P[:n_left]),
                            materials[1].internal_energy(rho[n_left:], P[n_left:])])
    m = np.concatenate([np.full(n_left, mass), np.full(n_right, mass_right)])
    h = support_radius(m / rho, eta, 1)
    return ParticleState(x=x, v=v, m=m, u=u, h=h, box=np.array([BOX_LENGTH]), material=material,
                         volume=m / rho)

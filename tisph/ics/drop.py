"""A 2D region of one material at rest in another, in pressure equilibrium: a disc (a drop) or a
planar stripe, in a periodic box.

Material 0 fills the box outside the region, material 1 the region: the disc of ``radius``
about the box's centre, or (``shape`` "stripe") the band |y - L_y / 2| < L_y / 4.  Both
materials sit on one cubic lattice of ``n`` points per unit length (:func:`tisph.ics.lattice.
cubic_lattice`), each point taking the material of the region it lies in: a lattice per material
at equal spacing, so that the volumes, and with them the energy form's H, are continuous across
the contact and the masses jump by the density ratio.  Equal masses would put one light particle
per ratio^(1/2) dense spacings in each direction in 2D (31 at 1 : 1000), the light side then
resolved by a handful of particles (docs/materials.md, "A water drop at rest").

Every particle is at rest at the one pressure ``pressure``; its u is its own material's
internal_energy(rho, P) (tisph.numerics.eos: an ideal or a stiffened gas), its volume V = m / rho
the lattice cell, H = 2 eta V^(1/2).  The state carries ``material`` and ``volume`` (the energy
form's lagged weight starts from them, docs/physics.md, "A stiffened gas").
"""
from __future__ import annotations

import logging
import math
import numbers

import numpy as np

from tisph.ics.lattice import cubic_lattice
from tisph.numerics.state import ParticleState, support_radius

log = logging.getLogger(__name__)

OUTER = 0
INNER = 1
SHAPES = ("disc", "stripe")
#: The stripe's half-width in units of the box's height.
STRIPE_HALF_WIDTH = 0.25


def inside(points, box, *, shape: str = "disc", radius: float = 0.25) -> np.ndarray:
    """Whether ``points`` (N, 2) lie in the region of material 1: the disc of ``radius`` about
    the centre of ``box`` (the periodic minimum image), or the stripe |y - L_y / 2| < L_y / 4."""
    points = np.asarray(points, dtype=np.float64)
    box = np.asarray(box, dtype=np.float64)
    offset = points - 0.5 * box
    offset -= box * np.round(offset / box)
    if shape == "stripe":
        return np.abs(offset[:, 1]) < STRIPE_HALF_WIDTH * box[1]
    return np.sum(offset * offset, axis=1) < radius * radius


def check_region(n, box, *, shape: str, radius: float) -> None:
    """ValueError in one line for a set-up that cannot be built (module docstring)."""
    if isinstance(n, bool) or not (isinstance(n, numbers.Integral) and n > 0):
        raise ValueError(f"n (lattice points per unit length) must be a positive integer, got n={n}")
    if shape not in SHAPES:
        raise ValueError(f"unknown shape {shape!r} (choose from {', '.join(SHAPES)})")
    if shape == "disc":
        width = float(np.min(box))
        if not (math.isfinite(radius) and 0.0 < radius < 0.5 * width):
            raise ValueError(f"the drop must fit the box: need 0 < radius < {0.5 * width:g} (half the "
                             f"box's side), got radius={radius:g}")
        if radius * n < 1.0:
            raise ValueError(f"the drop is narrower than the lattice: radius x n = {radius * n:.3g} < 1 "
                             f"(radius={radius:g}, n={n})")


def region_initial_state(n: int, *, materials: tuple, rho_outer: float, rho_inner: float, pressure: float,
                         shape: str = "disc", radius: float = 0.25, box=(1.0, 1.0),
                         eta: float = 1.2) -> ParticleState:
    """Particles of the module docstring's set-up: ``materials`` the (outer, inner) equations of
    state (tisph.numerics.eos), their densities ``rho_outer`` and ``rho_inner``, the uniform
    ``pressure``; ``n`` lattice points per unit length in both materials."""
    box = np.asarray(box, dtype=np.float64)
    if box.shape != (2,) or not np.all(box > 0):
        raise ValueError(f"the box must be two positive lengths, got {box.tolist()}")
    check_region(n, box, shape=shape, radius=radius)
    if len(materials) != 2:
        raise ValueError(f"the set-up takes an (outer, inner) pair of materials, got {len(materials)}")
    for name, value in (("rho_outer", rho_outer), ("rho_inner", rho_inner), ("pressure", pressure)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be positive, got {name}={value}")
    counts = [max(1, int(round(n * length))) for length in box]
    x = cubic_lattice(counts, 0.0, box)
    material = np.where(inside(x, box, shape=shape, radius=radius), INNER, OUTER).astype(np.int32)
    if not np.any(material == INNER):
        raise ValueError(f"n={n} is too coarse: the {shape} holds no lattice point")
    cell = float(np.prod(box / counts))
    rho = np.where(material == INNER, float(rho_inner), float(rho_outer))
    u = np.empty(len(x))
    for k, eos in enumerate(materials):
        mine = material == k
        u[mine] = eos.internal_energy(rho[mine], pressure)
    volume = np.full(len(x), cell)
    log.info("%s of material 1 in material 0, n=%d: %d + %d particles, density ratio %.4g", shape, n,
             int(np.sum(material == OUTER)), int(np.sum(material == INNER)), rho_inner / rho_outer)
    return ParticleState(x=x, v=np.zeros_like(x), m=rho * cell, u=u, h=support_radius(volume, eta, 2),
                         box=box, material=material, volume=volume)

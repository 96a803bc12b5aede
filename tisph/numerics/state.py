"""Host-side (numpy) particle state: what initial conditions produce and snapshots store.

Conventions used throughout tisph:

* ``x`` has shape (N, d) and lies in the periodic box [0, box_k) in each dimension k.
* ``h`` is the kernel **support radius** H (the kernel vanishes for r >= H).  The
  conventional smoothing length of Monaghan's M4 notation is H / 2, and a scene's
  ``eta`` is defined by H = 2 eta V^(1/d), V the particle volume (volume element of the formulation).
* ``u`` is the specific internal energy, ``m`` the mass, ``ids`` start at 1.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: The per-particle arrays a state holds only where its run has them (None otherwise).
OPTIONAL = ("material", "volume")


@dataclass
class ParticleState:
    """Particle arrays of one run at one time, on the host.

    Attributes
    ----------
    x, v : (N, d) float arrays of positions and velocities.
    m, u, h : (N,) float arrays: mass, specific internal energy, support radius H.
    box : (d,) float array of periodic box lengths.
    ids : (N,) int64 particle identifiers, from 1.
    time : simulated time.
    material : (N,) int32 material ids (rows of the run's material table, tisph.numerics.eos), or
        None: every particle is material 0.
    volume : (N,) float particle volumes V_i = m_i / rho_i (the energy form's pressure weight starts
        from them, ``sph.weight = pressure``), or None where the initial conditions give none.
    """

    x: np.ndarray
    v: np.ndarray
    m: np.ndarray
    u: np.ndarray
    h: np.ndarray
    box: np.ndarray
    ids: np.ndarray = None
    time: float = 0.0
    extra: dict = field(default_factory=dict)
    material: np.ndarray = None
    volume: np.ndarray = None

    def __post_init__(self):
        self.x = np.ascontiguousarray(np.atleast_2d(np.asarray(self.x, dtype=np.float64)))
        if self.x.shape[0] == 1 and self.x.shape[1] != len(np.atleast_1d(self.box)):
            self.x = self.x.T.copy()
        n, d = self.x.shape
        self.box = np.asarray(np.atleast_1d(self.box), dtype=np.float64)
        self.v = np.ascontiguousarray(np.asarray(self.v, dtype=np.float64).reshape(n, d))
        for name in ("m", "u", "h"):
            arr = np.asarray(getattr(self, name), dtype=np.float64)
            if arr.ndim == 0:
                arr = np.full(n, float(arr))
            setattr(self, name, np.ascontiguousarray(arr.reshape(n)))
        if self.ids is None:
            self.ids = np.arange(1, n + 1, dtype=np.int64)
        self.ids = np.asarray(self.ids, dtype=np.int64).reshape(n)
        if self.material is not None:
            self.material = np.asarray(self.material, dtype=np.int32).reshape(n)
        if self.volume is not None:
            self.volume = np.ascontiguousarray(np.asarray(self.volume, dtype=np.float64).reshape(n))
        if self.box.shape != (d,):
            raise ValueError(f"box has {self.box.size} lengths but positions are {d}-dimensional")

    @property
    def n(self) -> int:
        return self.x.shape[0]

    @property
    def dim(self) -> int:
        return self.x.shape[1]

    def copy(self) -> "ParticleState":
        return ParticleState(
            x=self.x.copy(), v=self.v.copy(), m=self.m.copy(), u=self.u.copy(),
            h=self.h.copy(), box=self.box.copy(), ids=self.ids.copy(), time=self.time,
            extra={k: np.array(v, copy=True) for k, v in self.extra.items()},
            **{name: _apply(getattr(self, name), np.copy) for name in OPTIONAL},
        )

    def sorted_by_id(self) -> "ParticleState":
        """A copy with particles in ascending id order (the engine reorders them by cell)."""
        order = np.argsort(self.ids, kind="stable")
        return ParticleState(
            x=self.x[order], v=self.v[order], m=self.m[order], u=self.u[order],
            h=self.h[order], box=self.box.copy(), ids=self.ids[order], time=self.time,
            extra={k: np.asarray(v)[order] for k, v in self.extra.items()},
            **{name: _apply(getattr(self, name), lambda a: a[order]) for name in OPTIONAL},
        )


def _apply(array, function):
    """``function(array)``, None for None (an optional field a state does not hold)."""
    return None if array is None else function(array)


def support_radius(volume: np.ndarray, eta: float, dim: int) -> np.ndarray:
    """Support radius H = 2 eta V^(1/d) for particle volumes V."""
    return 2.0 * eta * np.asarray(volume, dtype=np.float64) ** (1.0 / dim)


def neighbour_number(eta: float, dim: int) -> float:
    """Mean neighbour number inside the support, N = omega_d (2 eta)^d, for a uniform lattice."""
    unit_ball = {1: 2.0, 2: np.pi, 3: 4.0 * np.pi / 3.0}[dim]
    return unit_ball * (2.0 * eta) ** dim

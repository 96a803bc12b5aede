"""Particle store: Taichi fields in struct-of-arrays layout, only the fields a run needs.

A store is sized for exactly ``n`` particles of dimension ``dim``.  Optional fields are
allocated only when the run needs them:

* ``q`` (internal-energy density, Makino 2010 eq. 11) only for the energy formulations;
* ``curl`` and ``balsara`` only when the Balsara (1995) switch is on (2D/3D);
* ``alpha`` (per-particle viscosity parameter) only with the Morris & Monaghan (1997) switch;
* ``gradh`` (the grad-h correction factor) only for grad-h formulations.
"""

import numpy as np
import taichi as ti

from . import backend
from .state import ParticleState


@ti.data_oriented
class ParticleStore:
    """Per-particle fields.

    Always present: x, v (velocity at the last kick), vp (velocity predicted to the current
    time), acc, u (specific energy at the last kick), up (predicted), udot, m, h (support radius),
    rho, P, divv, vsig, cs (sound speed), ids, h_next (the last Newton proposal for h, the next
    step's first guess), h_prev (the previous step's h_next, 0 while there is none, from which
    the next guess is extrapolated) and a scratch field for the h iteration.
    """

    def __init__(self, n: int, dim: int, *, energy_density: bool = False, curl: bool = False,
                 gradh: bool = False, alpha: bool = False):
        if n <= 0:
            raise ValueError(f"a store needs at least one particle, got {n}")
        if dim not in (1, 2, 3):
            raise ValueError(f"dimension must be 1, 2 or 3, got {dim}")
        real = backend.real()
        self.n, self.dim = n, dim
        self.real = real
        vec = ti.types.vector(dim, real)
        self.x = ti.Vector.field(dim, real, n)
        self.v = ti.Vector.field(dim, real, n)
        self.vp = ti.Vector.field(dim, real, n)
        self.acc = ti.Vector.field(dim, real, n)
        self.u = ti.field(real, n)
        self.up = ti.field(real, n)
        self.udot = ti.field(real, n)
        self.m = ti.field(real, n)
        self.h = ti.field(real, n)
        self.rho = ti.field(real, n)
        self.P = ti.field(real, n)
        self.divv = ti.field(real, n)
        self.vsig = ti.field(real, n)
        self.cs = ti.field(real, n)  # sound speed of the predicted u, set by the density pass
        self.ngb = ti.field(ti.i32, n)
        self.ids = ti.field(ti.i64, n)
        self.scratch = ti.field(real, n)
        self.h_next = ti.field(real, n)  # the last density pass's Newton proposal for h
        self.h_prev = ti.field(real, n)  # the previous step's h_next (0: no history yet)
        self.has_q, self.has_curl, self.has_gradh = energy_density, curl, gradh
        self.q = ti.field(real, n) if energy_density else None
        self.curl = ti.field(real, n) if curl else None
        self.balsara = ti.field(real, n) if curl else None
        self.gradh = ti.field(real, n) if gradh else None
        self.alpha = ti.field(real, n) if alpha else None
        self._vec_type = vec

    # -- host transfer ------------------------------------------------------------------
    def load(self, state: ParticleState) -> None:
        """Copy a host state into the fields (velocities and energies taken as synchronised)."""
        if state.n != self.n or state.dim != self.dim:
            raise ValueError(f"state has {state.n} particles in {state.dim}D, store is {self.n} in {self.dim}D")
        dtype = np.float64 if self.real == ti.f64 else np.float32
        self.x.from_numpy(state.x.astype(dtype))
        self.v.from_numpy(state.v.astype(dtype))
        self.vp.from_numpy(state.v.astype(dtype))
        self.u.from_numpy(state.u.astype(dtype))
        self.up.from_numpy(state.u.astype(dtype))
        self.m.from_numpy(state.m.astype(dtype))
        self.h.from_numpy(state.h.astype(dtype))
        self.ids.from_numpy(state.ids.astype(np.int64))
        zeros = np.zeros(self.n, dtype=dtype)
        self.udot.from_numpy(zeros)
        self.acc.from_numpy(np.zeros((self.n, self.dim), dtype=dtype))
        self.divv.from_numpy(zeros)
        self.h_next.from_numpy(state.h.astype(dtype))
        self.h_prev.from_numpy(zeros)

    def arrays(self, names) -> dict:
        """The named fields as float64/int64 numpy arrays in the store's current (cell) order."""
        out = {}
        for name in names:
            f = getattr(self, name)
            if f is None:
                continue
            a = f.to_numpy()
            out[name] = a.astype(np.int64 if a.dtype.kind in "iu" else np.float64)
        return out

    def bytes_per_particle(self) -> float:
        """Bytes of particle data per particle (fields only; the neighbour grid is separate)."""
        size = 8 if self.real == ti.f64 else 4
        vec_fields = 4  # x, v, vp, acc
        scalar_fields = 13 + sum(f is not None for f in (self.q, self.curl, self.balsara, self.gradh, self.alpha))
        scalars = vec_fields * self.dim + scalar_fields
        return scalars * size + 4 + 8  # ngb (i32), ids (i64)

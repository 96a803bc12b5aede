"""Artificial thermal conductivity (Price 2008, J. Comput. Phys. 227, 10040, sec. 4-5).

A diffusion term in the energy equation that smooths the jump in u at a contact:

    du_i/dt += sum_j (m_j / rho_ij) alpha_u vsig^u_ij (u_i - u_j) x^_ij . grad_i Wbar_ij
    rho_ij   = (rho_i + rho_j) / 2

with x^_ij = x_ij / |x_ij|.  Since x^_ij . grad_i Wbar_ij <= 0 (dWbar/dr with kernel gradients,
-x_ij^T (C_i W_i + C_j W_j) x_ij / (2 r) with sph.gradient = linear), heat flows from the
hotter particle to the colder one; the term is antisymmetric in i, j after multiplication by
m_i, so total energy is conserved exactly.  Two signal speeds (``sph.conductivity_signal``):

* ``pressure``, vsig^u_ij = sqrt(|P_i - P_j| / rho_ij) (Price 2008, sec. 4): it vanishes where
  the pressures agree, so it acts where the formulation produces a pressure blip and not in a
  contact already in equilibrium.  That makes standard SPH's pressure (gamma-1) rho u
  continuous; for the energy form, whose pressure is continuous already, it does almost nothing.
* ``velocity``, vsig^u_ij = |v_ij . x^_ij| (Wadsley, Veeravalli & Couchman 2008; Price et al.
  2018, where Phantom takes it for self-gravitating gas): it acts where particles
  move against each other, in shear layers and shocks, whatever the pressure, and not in a
  contact at rest or carried with the flow.  It mixes u where a shear layer entrains gas, which
  the energy form does not do by itself: a particle carried across a contact keeps its u, and
  its pressure matches its surroundings', so nothing pushes it back (docs/energy-form.md).
"""
from __future__ import annotations

import taichi as ti

from tisph.numerics.particles import ParticleStore

#: The signal speeds of the term (``sph.conductivity_signal``; the module docstring).
CONDUCTIVITY_SIGNALS = ("pressure", "velocity")


@ti.data_oriented
class PriceConductivity:
    """The conductivity term with coefficient ``alpha_u`` (Price 2008 takes alpha_u = 1) and the
    signal speed ``signal`` (one of CONDUCTIVITY_SIGNALS, compiled in)."""

    def __init__(self, store: ParticleStore, alpha_u: float, signal: str = "pressure"):
        if signal not in CONDUCTIVITY_SIGNALS:
            raise ValueError(f"unknown conductivity signal {signal!r} "
                             f"(choose from {', '.join(CONDUCTIVITY_SIGNALS)})")
        self.store = store
        self.velocity_signal = signal == "velocity"
        self.configure(alpha_u)

    def configure(self, alpha_u: float) -> None:
        """Set alpha_u (a run constant of the store: the compiled term serves any value)."""
        if not alpha_u > 0:
            raise ValueError(f"conductivity alpha_u must be > 0 when switched on, got {alpha_u}")
        self.alpha_u = float(alpha_u)
        self.store.set_constants(alpha_u=self.alpha_u)

    @ti.func
    def signal(self, i, j, dx, r):
        """(rho_ij, the signal speed) of the pair: the mean density and |v_ij . x_ij| / r or
        sqrt(|P_i - P_j| / rho_ij) (the module docstring), both symmetric in i and j."""
        st = self.store
        rho_ij = 0.5 * (st.rho[i] + st.rho[j])
        vsig = 0.0
        if ti.static(self.velocity_signal):
            vsig = ti.abs((st.vp[i] - st.vp[j]).dot(dx)) / r
        else:
            vsig = ti.sqrt(ti.abs(st.P[i] - st.P[j]) / rho_ij)
        return rho_ij, vsig

    @ti.func
    def pair(self, i, j, dx, r, grad, du):
        """du_i/dt contribution of j (r > 0); ``grad`` = grad_i Wbar_ij, ``du`` = u_i - u_j (or the
        difference of the values reconstructed to the pair's midpoint, ``sph.reconstruct``)."""
        st = self.store
        rho_ij, vsig = self.signal(i, j, dx, r)
        return st.constant("alpha_u") * st.m[j] / rho_ij * vsig * du * grad.dot(dx) / r

    @ti.func
    def pair_both(self, i, j, dx, r, grad, du):
        """[i's :meth:`pair`, j's] with the signal speed and the kernel factor computed once: j's is
        pair(j, i, -dx, r, -grad, -du) to the last bit."""
        st = self.store
        rho_ij, vsig = self.signal(i, j, dx, r)
        alpha_u = st.constant("alpha_u")
        g = grad.dot(dx)
        return ti.Vector([alpha_u * st.m[j] / rho_ij * vsig * du * g / r,
                          alpha_u * st.m[i] / rho_ij * vsig * (-du) * g / r])

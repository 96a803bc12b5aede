"""Artificial thermal conductivity of Price (2008, J. Comput. Phys. 227, 10040, sec. 4-5).

A diffusion term in the energy equation that smooths the jump in u at a contact, so that the
pressure of standard SPH (P = (gamma-1) rho u) becomes continuous there:

    du_i/dt += sum_j (m_j / rho_ij) alpha_u vsig^u_ij (u_i - u_j) x^_ij . grad_i Wbar_ij
    rho_ij   = (rho_i + rho_j) / 2,     vsig^u_ij = sqrt(|P_i - P_j| / rho_ij)

with x^_ij = x_ij / |x_ij|.  Since x^_ij . grad_i Wbar_ij = dWbar/dr <= 0, heat flows from the
hotter particle to the colder one; the term is antisymmetric in i, j after multiplication by
m_i, so total energy is conserved exactly.  The signal speed vanishes in pressure equilibrium
only when the pressures agree, which is the point: it acts where the formulation produces a
pressure blip, and not in a contact already in equilibrium.
"""
from __future__ import annotations

import taichi as ti

from .particles import ParticleStore


@ti.data_oriented
class PriceConductivity:
    """The conductivity term with coefficient ``alpha_u`` (Price 2008 takes alpha_u = 1)."""

    def __init__(self, store: ParticleStore, alpha_u: float):
        self.store = store
        self.configure(alpha_u)

    def configure(self, alpha_u: float) -> None:
        """Set alpha_u (a run constant of the store: the compiled term serves any value)."""
        if not alpha_u > 0:
            raise ValueError(f"conductivity alpha_u must be > 0 when switched on, got {alpha_u}")
        self.alpha_u = float(alpha_u)
        self.store.set_constants(alpha_u=self.alpha_u)

    @ti.func
    def pair(self, i, j, dx, r, grad, du):
        """du_i/dt contribution of j (r > 0); ``grad`` = grad_i Wbar_ij, ``du`` = u_i - u_j (or the
        difference of the values reconstructed to the pair's midpoint, ``sph.reconstruct``)."""
        st = self.store
        rho_ij = 0.5 * (st.rho[i] + st.rho[j])
        vsig = ti.sqrt(ti.abs(st.P[i] - st.P[j]) / rho_ij)
        return st.constant("alpha_u") * st.m[j] / rho_ij * vsig * du * grad.dot(dx) / r

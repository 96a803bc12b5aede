"""Standard (density-energy) SPH with grad-h correction terms in place of the symmetrised kernel.

Springel & Hernquist 2002 (MNRAS 333, 649), in the form of Price 2012 (J. Comput. Phys. 231,
759, sec. 2.4 and 3) with H_i = 2 eta (m_i / rho_i)^(1/d):

    rho_i   = sum_j m_j W(r_ij, H_i)                       (gather: own support only)
    Omega_i = 1 + (H_i / (d rho_i)) d rho_i / d H_i,       f_i = 1 / Omega_i
    dv_i/dt = - sum_j m_j [f_i P_i / rho_i^2 grad_i W(r_ij, H_i) + f_j P_j / rho_j^2 grad_i W(r_ij, H_j)]
    du_i/dt =   f_i P_i / rho_i^2 sum_j m_j v_ij . grad_i W(r_ij, H_i)

These follow from the Lagrangian L = sum_i m_i (v_i^2 / 2 - u_i(rho_i, s_i)) with the density
and H_i solved together, so du_i/dt = (P_i / rho_i^2) d rho_i/dt exactly: the entropy of every
particle is conserved in continuous time (without viscosity).  f_i lives in ``store.gradh``.
"""
from __future__ import annotations

import taichi as ti

from tisph.numerics.formulations.base import GatherFormulation


@ti.data_oriented
class StandardGradhSPH(GatherFormulation):
    name = "standard-gradh"
    equations_of_state = ("ideal", "stiffened")
    description = "Density-energy SPH with grad-h terms (Springel & Hernquist 2002; Price 2012)"
    particle_fields = (GatherFormulation.GRADH,)

    @ti.func
    def volume_weight(self, j):
        return self.store.m[j]

    @ti.func
    def finish_density(self, i, tot):
        st = self.store
        rho = tot[0]
        st.rho[i] = rho
        st.P[i] = self.gamma_minus_1(i) * rho * st.up[i]
        if ti.static(self.stiff):  # the stiffened gas's P = (gamma - 1) rho u - gamma p_inf
            st.P[i] -= st.material_constant(i, "gamma_p_inf")
        f = 1.0
        if ti.static(not self.fixed_h):
            f = 1.0 / self.omega(st.h[i], rho, tot[1])
        st.gradh[i] = f

    @ti.func
    def force_pair(self, i, j, dx, r, gi, gj):
        st = self.store
        term_i = st.gradh[i] * st.P[i] / (st.rho[i] * st.rho[i])
        term_j = st.gradh[j] * st.P[j] / (st.rho[j] * st.rho[j])
        out = ti.Vector([0.0] * (self.dim + 1))
        a = -st.m[j] * (term_i * gi + term_j * gj)
        for k in ti.static(range(self.dim)):
            out[k] = a[k]
        out[self.dim] = st.m[j] * term_i * (st.vp[i] - st.vp[j]).dot(gi)
        return out

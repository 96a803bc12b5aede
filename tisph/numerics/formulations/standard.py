"""Standard (density-energy) SPH, the seed's "normal" formulation (Makino 2010).

    rho_i   = sum_j m_j Wbar_ij                                              (1)
    P_i     = (gamma_i - 1) rho_i u_i          (gamma_i: i's material, tisph.numerics.eos)
    dv_i/dt = - sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2) grad_i Wbar_ij          (6)
    du_i/dt = 1/2 sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2) v_ij . grad_i Wbar_ij
"""
from __future__ import annotations

import taichi as ti

from tisph.numerics.formulations.base import SymmetrisedFormulation
from tisph.numerics.symmetric_force import both_sides


@ti.data_oriented
class StandardSPH(SymmetrisedFormulation):
    name = "standard"
    equations_of_state = ("ideal", "stiffened")
    description = "Density-energy SPH with the symmetrised kernel (Makino 2010, eqs. 1-6; Monaghan 1992)"
    particle_fields = ()

    @ti.func
    def volume_weight(self, j):
        return self.store.m[j]

    @ti.func
    def finish_density(self, i, tot):
        st = self.store
        y = self.volume_sum(tot)
        st.rho[i] = y
        st.P[i] = self.gamma_minus_1(i) * y * st.up[i]
        if ti.static(self.stiff):  # the stiffened gas's P = (gamma - 1) rho u - gamma p_inf
            st.P[i] -= st.material_constant(i, "gamma_p_inf")

    @ti.func
    def force_pair(self, i, j, dx, r, gi, gj):
        grad = 0.5 * (gi + gj)  # grad_i Wbar_ij
        st = self.store
        term = st.P[i] / (st.rho[i] * st.rho[i]) + st.P[j] / (st.rho[j] * st.rho[j])
        out = ti.Vector([0.0] * (self.dim + 1))
        a = -st.m[j] * term * grad
        for k in ti.static(range(self.dim)):
            out[k] = a[k]
        out[self.dim] = 0.5 * st.m[j] * term * (st.vp[i] - st.vp[j]).dot(grad)
        return out

    @ti.func
    def force_pair_both(self, i, j, dx, r, gi, gj):
        """Both particles' :meth:`force_pair` with the pressure term and grad_i Wbar_ij once (j's is
        force_pair(j, i, -dx, r, -gj, -gi) to the last bit: the term is symmetric, j's gradient -grad)."""
        grad = 0.5 * (gi + gj)
        st = self.store
        term = st.P[i] / (st.rho[i] * st.rho[i]) + st.P[j] / (st.rho[j] * st.rho[j])
        work = (st.vp[i] - st.vp[j]).dot(grad)
        return both_sides(-st.m[j] * term * grad, 0.5 * st.m[j] * term * work,
                          -st.m[i] * term * (-grad), 0.5 * st.m[i] * term * work)

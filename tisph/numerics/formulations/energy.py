"""Energy form SPH with a Lagrangian force: ``--formulation energy``, the energy form the apps use.

The seed's volume element V_i = U_i / q_i and pressure P_i = (gamma - 1) q_i (Makino 2010, eqs.
11, 12, 16), with the equations of motion derived from a Lagrangian in which H_i follows the
particle number density: pressure-energy SPH, Hopkins 2013 (MNRAS 428, 2840, sec. 2.2.2), the
equations of SWIFT's PressureEnergy scheme (whose sound speed sqrt(gamma Pbar / rho) and guard on
the grad-h term differ: docs/physics.md).  Why this and not
the seed's literal equations (:mod:`.energy_seed`): docs/energy-form.md.

Hopkins' general formalism with x_i = (gamma-1) m_i u_i (volume weight) and x~_i = 1: the
smoothing length follows the particle number density, the pressure is smoothed directly,

    n_i   = sum_j x~_j W(r_ij, H_i),       H_i = 2 eta n_i^(-1/d)
    Pbar_i = (gamma-1) q_i,   q_i = sum_j m_j u_j W(r_ij, H_i)
    rho_i = sum_j m_j W(r_ij, H_i)          (not eq. 17: viscosity, conductivity, gradient volumes,
                                             output, images)

and, with P-bar written through q,

    f_ij    = 1 - a_i x~_j / (m_j u_j),   a_i = (H_i / (d n_i)) (dq_i/dH_i) [1 + (H_i / (d n_i)) dn_i/dH_i]^-1
              (the bracket floored at OMEGA_MIN = 0.1)
    dv_i/dt = - sum_j (gamma-1) m_j u_j u_i [f_ij / q_i grad_i W(r_ij, H_i) + f_ji / q_j grad_i W(r_ij, H_j)]
    du_i/dt =   sum_j (gamma-1) m_j u_j u_i f_ij / q_i  v_ij . grad_i W(r_ij, H_i)

with x~_j = 1, or with ``h_from = phase`` x~_j = 1 / kappa_j, a weight each particle carries
(Hopkins' formalism holds for any such x~, his sec. 2.1; tisph.numerics.phase).
(SWIFT's (gamma-1)^2 / Pbar_i is (gamma-1) / q_i.)  Momentum is conserved pairwise and total
energy exactly in continuous time for any f_ij, since the same f_ij appears in both.  a_i lives
in ``store.gradh``.  With several materials x_j = (gamma_j - 1) m_j u_j carries each particle's
gamma into the sums and the pair terms (:meth:`EnergySPH.materials_force_pair`; docs/physics.md,
"Several materials").  f_ij grows without bound as u_j -> 0 next to a hot particle: the known weak
spot of pressure-energy SPH at strong contrasts of u.
"""
import taichi as ti

from tisph.numerics.formulations.base import ENERGY_DENSITY, GatherFormulation
from tisph.numerics.symmetric_force import both_sides


@ti.data_oriented
class EnergySPH(GatherFormulation):
    name = "energy"
    equations_of_state = ("ideal", "stiffened")
    description = "Energy form SPH (Makino 2010) with grad-h terms: pressure-energy SPH, Hopkins 2013"
    particle_fields = (ENERGY_DENSITY, GatherFormulation.GRADH)
    supports_phase = True
    n_extra = 3  # q, dq/dH, rho

    @ti.func
    def volume_weight(self, j):
        """x~_j of the sum that sets H: 1, or 1 / kappa_j with phase weights (tisph.numerics.phase)."""
        w = 1.0
        if ti.static(self.phase_h):
            w = 1.0 / self.store.kappa[j]
        return w

    @ti.func
    def target_weight(self, i):
        return 1.0

    @property
    def general(self) -> bool:
        """Whether P_i comes from the equation of state at rho_i = m_i y_i / x_i rather than being
        y_i itself: the seed's weight with a stiffened gas, or the lagged weight (docs/materials.md);
        the pressure weight keeps P_i = y_i."""
        return (self.stiff and self.weight == "energy") or self.weight == "lagged"

    @property
    def weighted(self) -> bool:
        """Whether the sums are y_i = sum_j x_j W_ij rather than q_i (several materials, or a weight
        from stored volumes)."""
        return self.materials or self.weight != "energy"

    @ti.func
    def pressure_weight(self, j):
        """x_j (docs/materials.md, "A liquid among gases"): (gamma_j - 1) m_j u_j, the weight of j in
        Pbar (several materials); with sph.weight = lagged P_j^alpha V_j, P_j of j's material at
        m_j / V_j and u_j, V_j = x_j / y_j of j's last density pass (store.volume); with sph.weight =
        pressure P_j V_j the same way, V_j j's volume at the last pass's smoothed pressure; with
        sph.weight = continuity P_j V_j of a stiffened gas at its integrated density, a gas's
        (gamma_j - 1) m_j u_j."""
        st = self.store
        x = 0.0
        if ti.static(self.weight == "lagged"):
            V = st.volume[j]
            x = ti.pow(self.eos_pressure(j, st.m[j] / V, st.up[j]), st.constant("weight_alpha")) * V
        elif ti.static(self.weight == "pressure"):
            V = st.volume[j]
            x = self.eos_pressure(j, st.m[j] / V, st.up[j]) * V
        elif ti.static(self.weight == "continuity"):
            x = self.gamma_minus_1(j) * st.m[j] * st.up[j]
            if self.liquid(j):  # P_j V_j at j's integrated density, predicted to this pass (st.rho)
                x = self.eos_pressure(j, st.rho[j], st.up[j]) * (st.m[j] / st.rho[j])
        else:
            x = self.gamma_minus_1(j) * st.m[j] * st.up[j]
        return x

    @ti.func
    def extra_pair(self, i, j, w, dwdh):
        st = self.store
        U = st.m[j] * st.up[j]
        if ti.static(self.weighted):  # the sums are y_i and dy_i/dH_i
            U = self.pressure_weight(j)
        return ti.Vector([U * w, U * dwdh, st.m[j] * w])

    @ti.func
    def finish_density(self, i, tot):
        st = self.store
        n = tot[0]
        k = ti.static(self.extra_offset)
        q = tot[k]
        if ti.static(self.general):  # tot[k] is y_i; V_i = x_i / y_i, P_i from i's equation of state
            rho = st.m[i] * q / self.pressure_weight(i)
            st.q[i] = q
            st.rho[i] = rho
            st.P[i] = self.eos_pressure(i, rho, st.up[i])
        elif ti.static(self.weighted):  # tot[k] is Pbar_i; q_i = Pbar_i / (gamma_i - 1)
            st.P[i] = q
            st.q[i] = q / self.gamma_minus_1(i)
        else:
            st.q[i] = q
            st.P[i] = self.gamma_minus_1(i) * q
        if ti.static(self.weight == "pressure"):  # i's material's density at P_i = y_i and u_i
            st.rho[i] = (q + self.gamma_p_inf(i)) / (self.gamma_minus_1(i) * st.up[i])
        elif ti.static(self.weight == "continuity"):
            if not self.liquid(i):  # a gas's density at P_i = y_i; a stiffened gas keeps its own
                st.rho[i] = q / (self.gamma_minus_1(i) * st.up[i])
        elif ti.static(not self.general):
            st.rho[i] = tot[k + 2]
        a = 0.0
        if ti.static(not self.fixed_h):
            H = st.h[i]
            a = H / (ti.static(float(self.dim)) * n) * tot[k + 1] / self.omega(H, n, tot[1])
        st.gradh[i] = a

    @ti.func
    def liquid(self, i):
        """Whether particle i is a stiffened gas (p_inf > 0), whose volume sph.weight = continuity
        integrates in time."""
        return self.gamma_p_inf(i) > 0.0

    @ti.func
    def force_pair(self, i, j, dx, r, gi, gj):
        out = ti.Vector([0.0] * (self.dim + 1))
        if ti.static(self.general):
            out = self.general_force_pair(i, j, gi, gj)
        elif ti.static(self.weighted):
            out = self.materials_force_pair(i, j, gi, gj)
        else:
            st = self.store
            gm1 = self.gamma_minus_1(i)
            ui = st.up[i]
            uj = st.up[j]
            f_ij, f_ji = self.gradh_factors(i, j)
            a = -gm1 * st.m[j] * uj * ui * (f_ij / st.q[i] * gi + f_ji / st.q[j] * gj)
            for k in ti.static(range(self.dim)):
                out[k] = a[k]
            out[self.dim] = gm1 * st.m[j] * uj * ui * f_ij / st.q[i] * (st.vp[i] - st.vp[j]).dot(gi)
        return out

    @ti.func
    def gradh_factors(self, i, j):
        """(f_ij, f_ji) of one gamma: f_ij = 1 - a_i x~_j / (m_j u_j) (the module docstring)."""
        st = self.store
        return (1.0 - st.gradh[i] * self.volume_weight(j) / (st.m[j] * st.up[j]),
                1.0 - st.gradh[j] * self.volume_weight(i) / (st.m[i] * st.up[i]))

    @ti.func
    def force_pair_both(self, i, j, dx, r, gi, gj):
        """Both particles' :meth:`force_pair` (the symmetric force pass): with one gamma, f_ij, f_ji,
        their quotients by q and the pair's vector once (j's terms are force_pair(j, i, -dx, r, -gj,
        -gi) to the last bit); with several materials or a stored weight, the two calls."""
        out = ti.Vector([0.0] * (2 * self.dim + 2))
        if ti.static(self.general or self.weighted):
            out = self.force_pair_twice(i, j, dx, r, gi, gj)
        else:
            st = self.store
            gm1 = self.gamma_minus_1(i)
            ui = st.up[i]
            uj = st.up[j]
            f_ij, f_ji = self.gradh_factors(i, j)
            pair = f_ij / st.q[i] * gi + f_ji / st.q[j] * gj
            vij = st.vp[i] - st.vp[j]
            s_i = gm1 * st.m[j] * uj * ui
            s_j = gm1 * st.m[i] * ui * uj
            out = both_sides(-s_i * pair, s_i * f_ij / st.q[i] * vij.dot(gi),
                             -s_j * (-pair), s_j * f_ji / st.q[j] * vij.dot(gj))
        return out

    @ti.func
    def materials_force_pair(self, i, j, gi, gj):
        """The pair term with a gamma per particle (docs/physics.md, "Several materials"):
        m_i dv_i/dt = -x_i x_j [f_ij / Pbar_i grad W(H_i) + f_ji / Pbar_j grad W(H_j)],
        m_i du_i/dt = x_i x_j f_ij / Pbar_i v_ij . grad W(H_i), f_ij = 1 - a_i x~_j / x_j."""
        st = self.store
        x_i = self.pressure_weight(i)
        x_j = self.pressure_weight(j)
        f_ij = 1.0 - st.gradh[i] * self.volume_weight(j) / x_j
        f_ji = 1.0 - st.gradh[j] * self.volume_weight(i) / x_i
        scale = x_i / st.m[i] * x_j  # x_i x_j / m_i
        out = ti.Vector([0.0] * (self.dim + 1))
        a = -scale * (f_ij / st.P[i] * gi + f_ji / st.P[j] * gj)
        for k in ti.static(range(self.dim)):
            out[k] = a[k]
        out[self.dim] = scale * f_ij / st.P[i] * (st.vp[i] - st.vp[j]).dot(gi)
        return out

    @ti.func
    def general_force_pair(self, i, j, gi, gj):
        """Hopkins' (2013, eqs. 7 - 8) pair term for any volume weight x, with P_i from i's equation
        of state (docs/materials.md, "A liquid among gases"), y_i = sum_j x_j W(r_ij, H_i) in store.q:
        m_i dv_i/dt = -x_i x_j [f_ij P_i / y_i^2 grad W(H_i) + f_ji P_j / y_j^2 grad W(H_j)],
        m_i du_i/dt = x_i x_j f_ij P_i / y_i^2 v_ij . grad W(H_i), f_ij = 1 - a_i x~_j / x_j."""
        st = self.store
        x_i = self.pressure_weight(i)
        x_j = self.pressure_weight(j)
        f_ij = 1.0 - st.gradh[i] * self.volume_weight(j) / x_j
        f_ji = 1.0 - st.gradh[j] * self.volume_weight(i) / x_i
        scale = x_i / st.m[i] * x_j
        p_i = f_ij * st.P[i] / (st.q[i] * st.q[i])
        p_j = f_ji * st.P[j] / (st.q[j] * st.q[j])
        out = ti.Vector([0.0] * (self.dim + 1))
        a = -scale * (p_i * gi + p_j * gj)
        for k in ti.static(range(self.dim)):
            out[k] = a[k]
        out[self.dim] = scale * p_i * (st.vp[i] - st.vp[j]).dot(gi)
        return out

    @ti.func
    def continuity_pair(self, i, j, dx, r):
        """j's term in the continuity equation of a stiffened gas i (sph.weight = continuity, over i's
        own support): x_j f_ij v_ij . grad_i W(r_ij, H_i).  Its sum over j divided by y_i is
        d ln rho_i / dt = (rho_i / P_i) du_i/dt of the pair terms (:meth:`materials_force_pair`), P_i
        = x_i rho_i / m_i i's pressure from its equation of state, so (rho_i, u_i) move along i's
        isentrope, du = P d(rho) / rho^2, to the integrator's accuracy (docs/materials.md)."""
        term = 0.0
        if r > 0.0:
            gi = self.support_gradient(i, dx, r)
            x_j = self.pressure_weight(j)
            f_ij = 1.0 - self.store.gradh[i] * self.volume_weight(j) / x_j
            term = x_j * f_ij * (self.store.vp[i] - self.store.vp[j]).dot(gi)
        return term

    @ti.func
    def finish_continuity(self, i, total):
        """A stiffened gas's d ln rho_i / dt = total / y_i (:meth:`continuity_pair`), a gas's rate 0 and
        its volume x_i / y_i (for snapshots); returns False where a stiffened gas's weight x_i (its
        pressure from its equation of state) or its y_i is not positive, which the weight cannot take."""
        st = self.store
        ok = True
        st.rho_rate[i] = 0.0
        if self.liquid(i):
            ok = self.pressure_weight(i) > 0.0 and st.P[i] > 0.0
            if ok:
                st.rho_rate[i] = total / st.P[i]
        else:
            st.volume[i] = self.pressure_weight(i) / st.P[i]
        return ok

    @ti.kernel
    def update_volumes(self):
        """The volumes from which the next pass's weights are taken (after the force pass, which used
        the old ones): sph.weight = lagged, V_i = x_i / y_i of this pass; sph.weight = pressure,
        V_i = m_i / rho_i = (gamma_i - 1) m_i u_i / (y_i + gamma_i p_inf,i), the volume of i's material
        at i's energy and the smoothed pressure y_i (tisph.numerics.eos.StiffenedGas), which leaves a
        volume error a gain of gamma p_inf / (P + gamma p_inf) < 1 in the next weight, where x_i / y_i
        leaves one of gamma p_inf / P (docs/physics.md)."""
        st = self.store
        for i in range(st.size()):
            if ti.static(self.weight == "pressure"):
                st.volume[i] = st.m[i] / st.rho[i]
            else:
                st.volume[i] = self.pressure_weight(i) / st.q[i]

"""Shared pieces of the formulations that use the seed's symmetrised kernel.

A formulation is a small set of Taichi-function hooks (in the spirit of SWIFT's hydro schemes);
the driver loops in :mod:`tisph.numerics.simulation` call them and never the other way round:

* ``volume_weight(j)``: omega_j, the particle's share in the "density" sum y_i = sum_j omega_j Wbar_ij
  whose inverse gives the volume element V_i = omega_i / y_i; ``finish_density`` reads y_i as
  ``self.volume_sum(tot)``;
* ``density_pair(i, j, dx, r)`` -> Vector[y, dy/dH_i, -v_ij . grad, curl..., extras..., own-support
  count] (``density_width`` entries; a formulation's own further sums sit in the extras);
* ``finish_density(i, tot)``: from the whole density-sum vector ``tot`` set rho (and q), P (and the
  grad-h factor); ``newton_support(i, y, dydh)`` proposes H_i from H_i = 2 eta (omega_i / y_i)^(1/d);
* ``force_pair(i, j, dx, r, gi, gj)`` -> Vector[acc (d), du/dt], ``gi``, ``gj`` = grad_i W(r_ij, H_i) and
  grad_i W(r_ij, H_j) (:meth:`GatherFormulation.support_gradient`, computed once per pair by the engine).

Symmetrised kernel (Makino 2010; Hernquist & Katz 1989): Wbar_ij = [W(r, H_i) + W(r, H_j)] / 2.
:class:`GatherFormulation` is the base of the grad-h formulations, whose density sums use each
particle's own support W(r, H_i) instead.
"""
from __future__ import annotations

import taichi as ti

from tisph.numerics.fields import PRESSURE, ParticleField, pressure_a_scale
from tisph.numerics.kernels import SmoothingKernel
from tisph.numerics.particles import ParticleStore
from tisph.numerics.symmetric_force import both_sides

#: The internal-energy density of the energy forms (Makino 2010, eq. 11; P = (gamma - 1) q, eq. 16),
#: written to snapshots and read back by restarts (a formulation's fields are declared as those of
#: tisph.numerics.fields are).
ENERGY_DENSITY = ParticleField(
    "q", "Smoothed internal energy densities q_i = sum_j m_j u_j W_ij of the particles (energy form SPH, "
    "Makino 2010, eq. 11; P = (gamma - 1) q, eq. 16)", "InternalEnergyDensities", PRESSURE, pressure_a_scale,
    role="derived")


@ti.data_oriented
class SymmetrisedFormulation:
    """Base for formulations whose sums use Wbar_ij and its gradient.

    A formulation declares its own data: ``particle_fields`` (:class:`tisph.numerics.fields.ParticleField`,
    the store fields it needs beyond the common ones), ``description`` (the snapshot's HydroScheme text).
    """

    name = "base"
    description = ""
    particle_fields: tuple = ()
    uses_gradh = False
    #: whether density_pair vanishes for r >= H_i (the driver then visits only i's own support)
    own_support_density = False
    #: the equations of state (tisph.numerics.eos) the formulation's hooks hold for
    equations_of_state = ("ideal",)

    def __init__(self, store: ParticleStore, kernel: SmoothingKernel, gamma: float, eta: float,
                 curl: bool, fixed_h: bool = False, h_from: str = "formulation", gradient: str = "kernel",
                 weight: str = "energy"):
        self.store = store
        # "linear": kernel gradients replaced by the integral approach's C_i x_ji W(r, H_i)
        self.linear = gradient == "linear"
        self.fixed_h = bool(fixed_h)
        self.kernel = kernel
        self.dim = store.dim
        # several materials: gamma from each particle's row of the material table (compiled in)
        self.materials = store.material is not None
        # a stiffened gas among them: P = (gamma - 1) rho u - gamma p_inf, c^2 = gamma (P + p_inf) / rho
        self.stiff = store.stiff
        # the energy form's volume weight (SimConfig.weight): energy, pressure or lagged
        self.weight = weight
        self.configure(gamma, eta)
        self.curl = bool(curl)
        self.ncurl = 0 if not curl else (1 if self.dim == 2 else 3)
        # H from the number density: H_i = 2 eta n_i^(-1/d), n_i = sum_j Wbar_ij, with the
        # formulation's own volume sum kept beside it (Hopkins 2013's x~ = 1 for these sums);
        # "phase": each particle counts 1 / kappa_j in n_i (tisph.numerics.phase, store.kappa)
        self.phase_h = h_from == "phase"
        self.number_h = h_from in ("number", "phase")
        # density-sum layout: [y_H, dy_H/dH, div-sum, curl..., (volume sum,) count], y_H the sum H follows
        self.volume_slot = 3 + self.ncurl if self.number_h else 0
        self.density_width = 4 + self.ncurl + (1 if self.number_h else 0)

    @classmethod
    def accepts_h_from(cls, h_from: str) -> bool:
        """Whether H may be set as ``h_from`` says (tisph.numerics.simulation.H_FROM): the symmetrised
        forces hold for any H."""
        return True

    def configure(self, gamma: float, eta: float) -> None:
        """Set gamma and eta (run constants of the store: the compiled hooks serve any values)."""
        self.gamma = float(gamma)
        self.eta = float(eta)
        self.store.set_constants(gamma_minus_1=self.gamma - 1.0,
                                 gamma_gamma_minus_1=self.gamma * (self.gamma - 1.0),
                                 support_target=(2.0 * self.eta) ** self.dim)

    @ti.func
    def gamma_minus_1(self, i):
        """gamma - 1 of particle i: the run's, or its material's where there are several."""
        g = self.store.constant("gamma_minus_1")
        if ti.static(self.materials):
            g = self.store.material_constant(i, "gamma_minus_1")
        return g

    @ti.func
    def support_weight(self, j):
        """The weight of j in the sum that sets H: 1 (number density), 1 / kappa_j (phase
        weights) or the volume weight omega_j."""
        w = 1.0
        if ti.static(self.phase_h):
            w = 1.0 / self.store.kappa[j]
        elif ti.static(not self.number_h):
            w = self.volume_weight(j)
        return w

    @ti.func
    def target_weight(self, i):
        """The right-hand side's weight in H_i^d y_i = (2 eta)^d x_i: 1 with a number density
        (phase weighted or not), else the volume weight omega_i."""
        w = 1.0
        if ti.static(not self.number_h):
            w = self.volume_weight(i)
        return w

    @ti.func
    def volume_sum(self, tot):
        """y_i = sum_j omega_j Wbar_ij from the density-sum vector (V_i = omega_i / y_i)."""
        return tot[self.volume_slot]

    @ti.func
    def integral_gradient(self, k, dx, r):
        """The integral approach's grad_i W(r_ij, H_k) = C_k x_ji W(r, H_k) (Garcia-Senz, Cabezon &
        Escartin 2012, A&A 538, A9, eqs. 7 - 9; dx = x_i - x_j, r > 0); the kernel's dW/dr x_ij / r
        where particle k's matrix could not be inverted (``corr_ok`` 0).  For k = j it is
        -(C_j x_ij W(r, H_j)), the gradient particle j assigns to the pair, which keeps the pair
        terms antisymmetric."""
        st = self.store
        H = st.h[k]
        g = ti.Vector([0.0] * self.dim)
        if st.corr_ok[k] == 1:
            w = self.kernel.w(r, H)
            c = st.corr[k]
            for a in ti.static(range(self.dim)):
                row = 0.0
                for b in ti.static(range(self.dim)):
                    row += c[a * self.dim + b] * dx[b]
                g[a] = -row * w
        else:
            g = (self.kernel.dw_dr(r, H) / r) * dx
        return g

    @ti.func
    def support_gradient(self, k, dx, r):
        """grad_i W(r_ij, H_k) for k = i or j, dx = x_i - x_j (zero at r = 0): the kernel's
        dW/dr x_ij / r, or with ``gradient = linear`` :meth:`integral_gradient`."""
        g = ti.Vector([0.0] * self.dim)
        if r > 0.0:
            if ti.static(self.linear):
                g = self.integral_gradient(k, dx, r)
            else:
                g = (self.kernel.dw_dr(r, self.store.h[k]) / r) * dx
        return g


    @ti.func
    def force_pair_both(self, i, j, dx, r, gi, gj):
        """[i's force_pair (d + 1), j's (d + 1)] of one pair for the symmetric force pass
        (tisph.numerics.symmetric_force).  A formulation may share work between the two sides; this
        one computes them apart (:meth:`force_pair_twice`)."""
        return self.force_pair_twice(i, j, dx, r, gi, gj)

    @ti.func
    def force_pair_twice(self, i, j, dx, r, gi, gj):
        """force_pair from both sides: j's is force_pair(j, i, -dx, r, -gj, -gi), the terms the gather
        computes from j's side."""
        d = ti.static(self.dim)
        a = self.force_pair(i, j, dx, r, gi, gj)
        b = self.force_pair(j, i, -dx, r, -gj, -gi)
        a_i = ti.Vector([a[k] for k in ti.static(range(d))])
        a_j = ti.Vector([b[k] for k in ti.static(range(d))])
        return both_sides(a_i, a[d], a_j, b[d])

    @ti.func
    def velocity_sums(self, out, wj, vij, g):
        """Add the pair's share of the div v and curl v sums (slots 2 and 3...) to ``out``."""
        res = out
        res[2] = -wj * vij.dot(g)
        if ti.static(self.ncurl == 1):
            res[3] = -wj * (vij[0] * g[1] - vij[1] * g[0])
        elif ti.static(self.ncurl == 3):
            c = vij.cross(g)
            res[3] = -wj * c[0]
            res[4] = -wj * c[1]
            res[5] = -wj * c[2]
        return res

    @ti.func
    def density_pair(self, i, j, dx, r):
        st = self.store
        Hi = st.h[i]
        Hj = st.h[j]
        wj = self.support_weight(j)
        w_i, dwdr_i, dwdh_i = self.kernel.w_all(r, Hi)
        w_j, dwdr_j, dwdh_j = self.kernel.w_all(r, Hj)
        out = ti.Vector([0.0] * self.density_width)
        out[0] = wj * 0.5 * (w_i + w_j)
        # d y_i / d H_i assuming the neighbours' supports scale with H_i (a collective Newton
        # step: with the symmetrised kernel half of y_i depends on H_j, and ignoring that halves
        # the convergence rate)
        out[1] = wj * 0.5 * (dwdh_i + dwdh_j * (Hj * (1.0 / Hi)))
        if r > 0.0:
            g = (0.5 * (dwdr_i + dwdr_j) * (1.0 / r)) * dx
            out = self.velocity_sums(out, wj, st.vp[i] - st.vp[j], g)
        if ti.static(self.number_h):
            out[self.volume_slot] = self.volume_weight(j) * 0.5 * (w_i + w_j)
        if r < Hi:
            out[self.density_width - 1] = 1.0
        return out

    @ti.func
    def newton_support(self, i, y, dydh):
        """Newton step on F(H) = H^d y(H) - (2 eta)^d omega_i (H = 2 eta V^(1/d), tisph.numerics.state),
        clamped to [1/2, 2] H.

        The derivative assumes the neighbours' supports scale with H_i; where that fails (two
        nearly coincident particles) the Newton step overshoots, so it is taken only while it is
        at most twice the plain fixed-point step H (target / H^d y)^(1/d) - H.
        """
        d = ti.static(self.dim)
        H = self.store.h[i]
        target = self.store.constant("support_target") * self.target_weight(i)
        Hd = H ** d
        F = Hd * y - target
        dF = d * H ** (d - 1) * y + Hd * dydh
        fixed_point = H * (target / ti.max(Hd * y, 1e-300)) ** (1.0 / d)
        Hnew = fixed_point
        if dF > 0.0:
            newton = H - F / dF
            if ti.abs(newton - H) <= 2.0 * ti.abs(fixed_point - H):
                Hnew = newton
        return ti.min(ti.max(Hnew, 0.5 * H), 2.0 * H)

    @ti.func
    def sound_speed(self, i):
        """c_i = sqrt(gamma_i (gamma_i - 1) u_i) for the ideal gas, gamma_i that of i's material; with
        a stiffened gas c_i^2 = gamma_i (P_i + p_inf,i) / rho_i from the particle's pressure and
        density (tisph.numerics.eos.StiffenedGas)."""
        c = 0.0
        if ti.static(self.stiff):
            st = self.store
            c2 = st.material_constant(i, "gamma") * (st.P[i] + st.material_constant(i, "p_inf")) / st.rho[i]
            c = ti.sqrt(ti.max(c2, 0.0))
        else:
            gg = self.store.constant("gamma_gamma_minus_1")
            if ti.static(self.materials):
                gg = self.store.material_constant(i, "gamma_gamma_minus_1")
            c = ti.sqrt(gg * ti.max(self.store.up[i], 0.0))
        return c

    @ti.func
    def gamma_p_inf(self, i):
        """gamma_i p_inf,i of particle i's material (0 unless a stiffened gas is compiled in)."""
        gp = 0.0
        if ti.static(self.stiff):
            gp = self.store.material_constant(i, "gamma_p_inf")
        return gp

    @ti.func
    def eos_pressure(self, i, rho, u):
        """P of particle i's material at density ``rho`` and energy ``u``: (gamma_i - 1) rho u, less
        gamma_i p_inf,i for a stiffened gas (tisph.numerics.eos)."""
        P = self.gamma_minus_1(i) * rho * u
        if ti.static(self.stiff):
            P -= self.gamma_p_inf(i)
        return P


OMEGA_MIN = 0.1
"""Floor of the grad-h denominator Omega_i = 1 + (H_i / (d y_i)) dy_i/dH_i.

Omega is close to 1 for a well-sampled particle; it falls towards 0 only when a particle has
almost no neighbours inside its own support (then y_i ~ its self term ~ H_i^-d and H_i is not
fixed by H_i^d y_i = const); the floor keeps the correction finite there.
"""


@ti.data_oriented
class GatherFormulation(SymmetrisedFormulation):
    """Base of the grad-h formulations: density sums over each particle's own support.

        y_i = sum_j omega_j W(r_ij, H_i),    H_i^d y_i = (2 eta)^d omega_i

    (Springel & Hernquist 2002, MNRAS 333, 649, sec. 2; Price 2012, J. Comput. Phys. 231, 759,
    sec. 2.4), so y_i depends on H_i alone and dy_i/dH_i = sum_j omega_j dW/dH(r_ij, H_i)
    exactly; the Newton step of the base class is then exact Newton.  div v and curl v use
    grad W(r, H_i) as well.  Subclasses list ``n_extra`` further sums, computed by
    ``extra_pair(i, j, w, dwdh)`` from w = W(r_ij, H_i) and dwdh = dW/dH(r_ij, H_i), which
    ``finish_density`` finds at ``tot[self.extra_offset + k]``.  The driver visits the pairs
    with r < H_i only (``own_support_density``).

    With ``fixed_h`` the supports do not depend on the density and every grad-h factor is 1.
    """

    uses_gradh = True
    own_support_density = True
    #: whether the grad-h terms hold with phase weights in the sum that sets H (``h_from = phase``)
    supports_phase = False
    n_extra = 0
    #: The grad-h factor of the force (its meaning is the subclass's), recomputed every density pass.
    GRADH = ParticleField("gradh", "grad-h correction factor of the force (recomputed every density pass)")

    @classmethod
    def accepts_h_from(cls, h_from: str) -> bool:
        """The grad-h terms assume the formulation's own H, or phase weights where they hold them."""
        return h_from == "formulation" or (h_from == "phase" and cls.supports_phase)

    def __init__(self, store: ParticleStore, kernel: SmoothingKernel, gamma: float, eta: float,
                 curl: bool, fixed_h: bool = False, h_from: str = "formulation", gradient: str = "kernel",
                 weight: str = "energy"):
        if not self.accepts_h_from(h_from):
            raise ValueError(f"h_from {h_from!r}: the grad-h terms of {self.name!r} assume its own "
                             "H prescription")
        super().__init__(store, kernel, gamma, eta, curl, fixed_h, gradient=gradient, weight=weight)
        self.phase_h = h_from == "phase"
        self.extra_offset = 3 + self.ncurl
        self.density_width = 4 + self.ncurl + self.n_extra


    @ti.func
    def density_pair(self, i, j, dx, r):
        st = self.store
        Hi = st.h[i]
        out = ti.Vector([0.0] * self.density_width)
        if r < Hi:
            wj = self.volume_weight(j)
            w, dwdr, dwdh = self.kernel.w_all(r, Hi)
            out[0] = wj * w
            out[1] = wj * dwdh
            if r > 0.0:
                out = self.velocity_sums(out, wj, st.vp[i] - st.vp[j], (dwdr / r) * dx)
            if ti.static(self.n_extra > 0):
                e = self.extra_pair(i, j, w, dwdh)
                for k in ti.static(range(self.n_extra)):
                    out[self.extra_offset + k] = e[k]
            out[self.density_width - 1] = 1.0
        return out

    @ti.func
    def omega(self, H, y, dydh):
        """Omega = 1 + (H / (d y)) dy/dH (Springel & Hernquist 2002), floored at OMEGA_MIN."""
        return ti.max(1.0 + H / (ti.static(float(self.dim)) * y) * dydh, ti.static(OMEGA_MIN))

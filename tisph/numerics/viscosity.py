"""Artificial viscosity: Monaghan (1997) signal-velocity form with an optional Balsara (1995) switch
and an optional Morris & Monaghan (1997) time-dependent viscosity parameter per particle.

The same for every formulation, with its rho_i (store.rho: Makino 2010 eq. 1 for standard SPH,
eq. 17 for energy-seed, sum_j m_j W(r_ij, H_i) for standard-gradh and energy):

    w_ij    = v_ij . x_ij / |x_ij|,  applied where w_ij < 0 (approaching), or with
              sph.reconstruct = linear where the reconstructed w^R_ij < 0 (tisph.numerics.engine; a
              receding pair can have it), w^R_ij then in place of w_ij
    vsig_ij = c_i + c_j - beta w_ij
    Pi_ij   = - alpha_ij vsig_ij w_ij / (rho_i + rho_j)
    dv_i/dt += - sum_j m_j Pi_ij grad_i Wbar_ij
    du_i/dt += 1/2 sum_j m_j Pi_ij v_ij . grad_i Wbar_ij

alpha_ij = A_ij (f_i + f_j) / 2 with the Balsara factor
f_i = |div v|_i / (|div v|_i + |curl v|_i + 1e-4 c_i / h_i) (h_i = H_i / 2), else alpha_ij = A_ij.
div v and curl v are the density pass's kernel-gradient sums, whatever sph.gradient is.
A_ij = alpha (constant) or, with the time-dependent switch, (alpha_i + alpha_j) / 2 where each
particle's alpha_i follows (Morris & Monaghan 1997, J. Comput. Phys. 136, 41, sec. 3; the
(alpha_max - alpha_i) factor of the source keeps alpha_i <= alpha_max, Rosswog et al. 2000,
A&A 360, 171, sec. 2.3)

    d alpha_i / dt = -(alpha_i - alpha_min) / tau_i + (alpha_max - alpha_i) max(-div v_i, 0),
    tau_i = h_i / (sigma c_i),

with alpha_max the scene's ``alpha``: alpha_i rises within a few steps of entering a shock and
decays to alpha_min over a few h / c elsewhere, so shear flows (KH) see little viscosity.
"""

import taichi as ti

from tisph import backend
from tisph.numerics.particles import ParticleStore
from tisph.numerics.symmetric_force import both_sides


@ti.data_oriented
class MonaghanViscosity:
    """Signal-velocity viscosity; ``balsara`` compiles the shear switch in (2D/3D only), and
    ``alpha_min`` (not None) the Morris & Monaghan time-dependent alpha_i (in ``store.alpha``)."""

    def __init__(self, store: ParticleStore, alpha: float, beta: float, balsara: bool,
                 alpha_min=None, decay: float = 0.1, serial=None):
        if balsara and store.dim == 1:
            raise ValueError("the Balsara switch needs a curl: it applies in 2D and 3D only")
        self.store = store
        self.balsara = bool(balsara)
        self.dim = store.dim
        self.switch = alpha_min is not None
        if self.switch and store.alpha is None:
            raise ValueError("the time-dependent switch needs a store with an alpha field")
        self.serial = backend.serial_loops(store.capacity) if serial is None else bool(serial)
        self.configure(alpha, beta, alpha_min, decay)

    def configure(self, alpha: float, beta: float, alpha_min=None, decay: float = 0.1) -> None:
        """Set the run's coefficients (run constants of the store: the compiled kernels serve any values)."""
        if alpha < 0 or beta < 0:
            raise ValueError(f"viscosity alpha and beta must be >= 0, got alpha={alpha}, beta={beta}")
        if self.switch != (alpha_min is not None):
            raise ValueError("this viscosity was built " + ("with" if self.switch else "without")
                             + " the time-dependent switch")
        if self.switch:
            if not 0.0 <= alpha_min <= alpha:
                raise ValueError(f"alpha_min must be in [0, alpha = {alpha}], got {alpha_min}")
            if not decay > 0.0:
                raise ValueError(f"the switch's decay constant sigma must be > 0, got {decay}")
        self.alpha = float(alpha)
        self.beta = float(beta)
        self.alpha_min = float(alpha_min) if self.switch else self.alpha
        self.decay = float(decay)
        self.store.set_constants(alpha=self.alpha, beta=self.beta, alpha_min=self.alpha_min,
                                 alpha_decay=self.decay)

    @ti.func
    def balsara_factor(self, i, c_i):
        st = self.store
        div = ti.abs(st.divv[i])
        return div / (div + ti.abs(st.curl[i]) + 1e-4 * c_i / (0.5 * st.h[i]))

    @ti.func
    def pi(self, i, j, c_i, c_j, w):
        """Pi_ij = -alpha_ij v_sig w / (rho_i + rho_j), v_sig = c_i + c_j - beta w (Monaghan 1997),
        alpha_ij the mean of the two alpha (the switch) times the mean Balsara factor."""
        st = self.store
        alpha = st.constant("alpha")
        if ti.static(self.switch):
            alpha = 0.5 * (st.alpha[i] + st.alpha[j])
        if ti.static(self.balsara):
            alpha *= 0.5 * (st.balsara[i] + st.balsara[j])
        vsig = c_i + c_j - st.constant("beta") * w
        return -alpha * vsig * w / (st.rho[i] + st.rho[j])

    @ti.func
    def pair(self, i, j, dx, r, grad, c_i, c_j, w):
        """[acc (d), du/dt] of particle i from j; ``w`` = v_ij . x_ij / r, or the reconstructed w^R_ij
        with sph.reconstruct = linear, already known negative; ``grad`` = grad_i Wbar_ij, the mean of
        the two supports' gradients (the integral approach's with sph.gradient = linear)."""
        st = self.store
        pi_ij = self.pi(i, j, c_i, c_j, w)
        out = ti.Vector([0.0] * (self.dim + 1))
        a = -st.m[j] * pi_ij * grad
        for k in ti.static(range(self.dim)):
            out[k] = a[k]
        out[self.dim] = 0.5 * st.m[j] * pi_ij * (st.vp[i] - st.vp[j]).dot(grad)
        return out

    @ti.func
    def pair_both(self, i, j, dx, r, grad, c_i, c_j, w):
        """[i's :meth:`pair` (d + 1), j's (d + 1)] with Pi_ij computed once: j's is pair(j, i, -dx, r,
        -grad, c_j, c_i, w) to the last bit (Pi_ij and w are symmetric in i and j)."""
        st = self.store
        pi_ij = self.pi(i, j, c_i, c_j, w)
        work = (st.vp[i] - st.vp[j]).dot(grad)
        return both_sides(-st.m[j] * pi_ij * grad, 0.5 * st.m[j] * pi_ij * work,
                          -st.m[i] * pi_ij * (-grad), 0.5 * st.m[i] * pi_ij * work)

    @ti.kernel
    def _evolve(self, dt: ti.f64):
        st = self.store
        a_min = st.constant("alpha_min")
        a_max = st.constant("alpha")
        ti.loop_config(serialize=self.serial)
        for i in range(st.size()):
            rate = st.constant("alpha_decay") * st.cs[i] / (0.5 * st.h[i])
            source = ti.max(-st.divv[i], 0.0)
            # backward Euler: unconditionally stable, keeps alpha_i in [alpha_min, alpha_max]
            st.alpha[i] = (st.alpha[i] + dt * (rate * a_min + source * a_max)) / (1.0 + dt * (rate + source))

    def evolve(self, dt: float) -> None:
        """Advance every alpha_i over dt with the div v and c of the density pass just done
        (backward Euler: the source and decay at the end of the step)."""
        if self.switch:
            self._evolve(dt)

    @ti.kernel
    def _fill(self, value: ti.f64):
        ti.loop_config(serialize=self.serial)
        for i in range(self.store.size()):
            self.store.alpha[i] = value

    def reset(self) -> None:
        """Start every alpha_i at alpha_min (smooth flow; shocks raise it within a few steps)."""
        if self.switch:
            self._fill(self.alpha_min)

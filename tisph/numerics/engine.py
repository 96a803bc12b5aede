"""Compiled engines, built once per signature and shared by every run of a process.

Taichi compiles a kernel of a ``@ti.data_oriented`` object once per object, and bakes in every
Python value it reads (a particle count, a box length, gamma).  A :class:`Engine` therefore holds
the Taichi objects of one kind of run (the particle store, neighbour grid, formulation,
viscosity, conductivity, integrator and the two driver loops) and reads every quantity that
changes from run to run from fields: the particle count and box (:class:`ParticleStore`), gamma
and eta, the viscosity and conductivity coefficients, the time-step factors and the energy floor.
What it compiles in is its :class:`EngineKey`: the formulation, kernel, dimension and precision
and the options that change the code.

:func:`acquire` hands a run a free engine of its key with room for its particles, building one
only when there is none; :func:`release` (called when the run's
:class:`tisph.numerics.simulation.Simulation` is closed or garbage-collected) makes it free again.  A
second run of the same scene in a process therefore compiles nothing, and two runs alive at once
never share an engine.  An engine sized for N particles runs any count up to N with the same
results bit for bit as one sized exactly (every loop stops at the count; the grid's cell budget
follows the count, not the capacity).  Across processes Taichi's offline cache
(:func:`tisph.backend.init`) skips compilation for an engine of the same key and capacity.
"""

import gc
import logging
import time
from dataclasses import dataclass
from typing import Callable, Dict, List

import taichi as ti

from tisph import backend
from tisph.numerics.colouring import BlockColouring
from tisph.numerics.conductivity import PriceConductivity
from tisph.numerics.config import SYMMETRIC_FROM
from tisph.numerics.eos import table_array
from tisph.numerics.fields import CARRY_GROUPS
from tisph.numerics.formulations import formulation_class
from tisph.numerics.integrator import NOT_FOUND, Leapfrog
from tisph.numerics.kernels import get_kernel
from tisph.numerics.neighbours import NeighbourGrid
from tisph.numerics.particles import ParticleStore
from tisph.numerics.symmetric_force import symmetric_force_body
from tisph.numerics.symmetric_slopes import symmetric_moment_body
from tisph.numerics.viscosity import MonaghanViscosity

log = logging.getLogger(__name__)


def symmetric_or_gather(force_pass: str, n: int) -> str:
    """The force pass a run of ``n`` particles takes for ``sph.force_pass`` (auto resolved)."""
    if force_pass != "auto":
        return force_pass
    return "symmetric" if n >= SYMMETRIC_FROM else "gather"


@dataclass(frozen=True)
class EngineKey:
    """What an engine compiles in: runs with equal keys share compiled kernels."""

    formulation: str
    kernel: str
    dim: int
    precision: str
    viscous: bool  # alpha > 0
    curl: bool  # the Balsara switch (2D/3D, viscous)
    switch: bool  # the Morris & Monaghan time-dependent alpha_i (viscous)
    conducting: bool  # artificial conductivity on (tisph.numerics.conductivity)
    h_continuous: bool
    h_from: str
    fixed_h: bool
    guard: bool
    track_candidates: bool
    serial: bool  # light loops serial (small runs on the CPU, tisph.backend.serial_loops)
    gradient: str = "kernel"  # "linear": integral-approach gradients (correction_pass)
    # "linear": viscosity and conductivity on values reconstructed to pair midpoints
    reconstruct: str = "none"
    conductivity_signal: str = "pressure"  # the conductivity's signal speed (only when conducting)
    materials: bool = False  # more than one material: a material id per particle (tisph.numerics.eos)
    stiff: bool = False  # a stiffened gas among the materials (p_inf compiled in)
    weight: str = "energy"  # the energy form's volume weight (SimConfig.weight)
    force_pass: str = "gather"  # or "symmetric": each pair once (SimConfig.force_pass, SYMMETRIC_FROM)

    @classmethod
    def of(cls, config, dim: int, n: int, track_candidates: bool = False) -> "EngineKey":
        """The key of a run of ``config`` (a :class:`tisph.numerics.simulation.SimConfig`) with ``n``
        particles."""
        viscous = config.alpha > 0.0
        active = backend.active()
        return cls(formulation=config.formulation, kernel=config.kernel, dim=int(dim),
                   precision=active.precision if active else "f64", viscous=viscous,
                   curl=bool(config.balsara) and viscous and dim > 1,
                   switch=bool(config.alpha_switch) and viscous, conducting=config.conductivity > 0.0,
                   h_continuous=bool(config.h_continuous), h_from=config.h_from,
                   fixed_h=bool(config.fixed_h), guard=bool(config.guard),
                   track_candidates=bool(track_candidates), serial=backend.serial_loops(n),
                   gradient=config.gradient, reconstruct=config.reconstruct,
                   conductivity_signal=(config.conductivity_signal if config.conductivity > 0.0
                                        else "pressure"), materials=config.multi_material,
                   stiff=config.stiff, weight=config.volume_weight,
                   force_pass=symmetric_or_gather(config.force_pass, n))


@ti.data_oriented
class Engine:
    """The Taichi objects and driver loops of one :class:`EngineKey`, for up to ``capacity`` particles.

    Two driver loops, both gathers (each particle i sums its neighbours j into its own fields;
    no float atomics in physics sums):

    * density pass: y_i = sum_j omega_j Wbar_ij with a Newton proposal for H_i
      (:meth:`density_pass`; with ``h_continuous`` :meth:`continuous_h` raises each proposal to
      max_j (H_j - r_ij), docs/energy-form.md);
    * force pass: the formulation's pair term, artificial viscosity, the Price (2008) artificial
      conductivity when on (tisph.numerics.conductivity), and the signal velocity (:meth:`force_pass`).
    """

    def __init__(self, key: EngineKey, capacity: int):
        self.key = key
        self.capacity = int(capacity)
        self.in_use = False
        form_cls = formulation_class(key.formulation)
        self.store = st = ParticleStore(self.capacity, key.dim, fields=form_cls.particle_fields,
                                        curl=key.curl, alpha=key.switch,
                                        linear_gradient=key.gradient == "linear",
                                        reconstruct=key.reconstruct == "linear", phase=key.h_from == "phase",
                                        materials=key.materials, stiff=key.stiff,
                                        weight=key.weight != "energy", continuity=key.weight == "continuity")
        self.kernel = get_kernel(key.kernel, key.dim)
        # gamma, eta and the coefficients below are placeholders until configure()
        self.form = form_cls(st, self.kernel, 5.0 / 3.0, 1.2, key.curl, fixed_h=key.fixed_h,
                             h_from=key.h_from, gradient=key.gradient, weight=key.weight)
        self.visc = MonaghanViscosity(st, 1.0, 3.0, key.curl, alpha_min=0.1 if key.switch else None,
                                      serial=key.serial) if key.viscous else None
        self.cond = PriceConductivity(st, 1.0, key.conductivity_signal) if key.conducting else None
        self.integrator = Leapfrog(st, guard=key.guard, serial=key.serial)
        # every field that outlives a step moves with its particle when the grid reorders them
        # (its declared carry group, tisph.numerics.fields); the rest are recomputed every step
        carry = tuple(tuple(getattr(st, f.name) for f in st.particle_fields if f.carry == group)
                      for group in CARRY_GROUPS)
        self.grid = NeighbourGrid(st, track_candidates=key.track_candidates, serial=key.serial, carry=carry)
        self._h_active = ti.field(ti.i8, self.capacity)  # H still moving in the current h iteration
        self._shared: Dict[str, object] = {}
        self._build_loops()

    def configure(self, config, state, u_floor: float) -> None:
        """Load ``state`` and set every run-time constant of ``config`` for a new run."""
        self.store.load(state)
        self.grid.reset()
        self.grid.cell_fraction = float(config.cell_fraction)
        self.form.configure(config.gamma, config.eta)
        self.store.set_constants(weight_alpha=config.weight_alpha)
        if self.key.materials:
            self.store.set_materials(table_array(config.material_table))
        if self.visc is not None:
            self.visc.configure(config.alpha, config.beta, config.alpha_min if self.key.switch else None,
                                config.alpha_decay)
            self.visc.reset()
        if self.cond is not None:
            self.cond.configure(config.conductivity)
        self.integrator.configure(cfl=config.cfl, acc_cfl=config.acc_cfl, u_floor=u_floor)
        self.store.set_constants(beta=config.beta,  # the signal velocity's (also without viscosity)
                                 reconstruct_shock=config.reconstruct_shock)

    def shared(self, name: str, build: Callable[[], object]):
        """A helper object compiled against this engine's fields (e.g. a renderer), built once."""
        if name not in self._shared:
            self._shared[name] = build()
        return self._shared[name]

    # -- pair loops ---------------------------------------------------------------------------
    def _build_loops(self) -> None:
        """The gathers of the driver loops: pair bodies folded over the neighbours (make_gather)."""
        st, grid, form = self.store, self.grid, self.form
        reconstruct = self.key.reconstruct == "linear"
        moment_pair, moment_slope_pair, kernel_slope_pair = self._gradient_pairs()

        @ti.func
        def add(a, b):
            return a + b

        @ti.func
        def larger(a, b):
            return ti.max(a, b)

        @ti.func
        def continuous_support(i, j, dx, r):
            return st.h_next[j] - r

        @ti.func
        def spread_shock(j, i, dx, r):
            """Raise shock_near of the particle i whose own support holds j to j's indicator (an
            exact float maximum, so the result does not depend on the order of the updates)."""
            if r < st.h[i]:
                ti.atomic_max(st.shock_near[i], st.shock[j])
            return 0.0

        if self.key.gradient == "linear" or reconstruct:
            self._moment_gather = grid.make_gather(moment_pair, add, own_support=True)
        self.symmetric = self.key.force_pass == "symmetric"
        if self.symmetric:
            self.colouring = BlockColouring(grid)
        if reconstruct and self.symmetric:
            # the sums of tau and of the slopes' moments each particle receives from the pairs it
            # is the partner of (tisph.numerics.symmetric_slopes)
            self.moments = ti.Vector.field(2 * self.key.dim ** 2 + self.key.dim, st.real, self.capacity)
            self._half_moment_gather = grid.make_half_gather(symmetric_moment_body(self), add)
        elif reconstruct:
            self._moment_slope_gather = grid.make_gather(moment_slope_pair, add, own_support=True)
        if reconstruct:
            self._kernel_slope_gather = grid.make_gather(kernel_slope_pair, add, own_support=True)
            self._shock_spread = grid.make_gather(spread_shock, larger)
        if self.key.h_continuous:
            self._continuity_gather = grid.make_gather(continuous_support, larger)
        self._density_gather = grid.make_gather(form.density_pair, add, own_support=form.own_support_density)
        if self.key.weight == "continuity":
            self._liquid_rate_gather = grid.make_gather(form.continuity_pair, add, own_support=True)
        force_body, force_reduce = self._force_terms(reconstruct)
        if self.symmetric:
            body = symmetric_force_body(self, reconstruct)
            self._half_force_gather = grid.make_half_gather(body, force_reduce)
        else:
            self._force_gather = grid.make_gather(force_body, force_reduce)

    def _force_terms(self, reconstruct: bool):
        """The force pass's pair body (the pair's acceleration, du/dt, signal velocity) and reduction."""
        form, visc, cond, st, d = self.form, self.visc, self.cond, self.store, self.key.dim
        viscous, conducting = self.key.viscous, cond is not None
        reconstructed_w, reconstructed_du, shock_factor = self._reconstruction_terms()

        @ti.func
        def force_reduce(a, b):
            out = a + b
            out[d + 1] = ti.max(a[d + 1], b[d + 1])
            return out

        @ti.func
        def force_body(i, j, dx, r):
            out = ti.Vector([0.0] * (d + 2))
            if r > 0.0:
                gi = form.support_gradient(i, dx, r)
                gj = form.support_gradient(j, dx, r)
                grad = 0.5 * (gi + gj)  # grad_i Wbar_ij
                fij = form.force_pair(i, j, dx, r, gi, gj)
                for k in ti.static(range(d + 1)):
                    out[k] = fij[k]
                c_i = st.cs[i]
                c_j = st.cs[j]
                w = (st.vp[i] - st.vp[j]).dot(dx) * (1.0 / r)
                w_neg = ti.min(w, 0.0)
                out[d + 1] = c_i + c_j - st.constant("beta") * w_neg
                kept = 1.0
                if ti.static(reconstruct):
                    kept = shock_factor(i, j)
                if ti.static(viscous):
                    w_visc = reconstructed_w(i, j, dx, r, w, kept)
                    if w_visc < 0.0:
                        vij = visc.pair(i, j, dx, r, grad, c_i, c_j, w_visc)
                        for k in ti.static(range(d + 1)):
                            out[k] += vij[k]
                if ti.static(conducting):
                    out[d] += cond.pair(i, j, dx, r, grad, reconstructed_du(i, j, dx, kept))
            return out

        return force_body, force_reduce

    def _reconstruction_terms(self):
        """The force body's reconstruction to pair midpoints: (reconstructed_w, reconstructed_du,
        shock_factor)."""
        st, d = self.store, self.key.dim
        reconstruct = self.key.reconstruct == "linear"

        @ti.func
        def project(gradient, dx, r):
            """(grad v . x_ij) . x_ij / r: the change of the pair's radial velocity over x_ij."""
            change = 0.0
            for a in ti.static(range(d)):
                row = 0.0
                for b in ti.static(range(d)):
                    row += gradient[a * d + b] * dx[b]
                change += row * dx[a]
            return change / r

        @ti.func
        def limited_sum(s_i, s_j):
            """Phi (s_i + s_j) with the van Leer (1974) limiter Phi = 4 q / (1 + q)^2, q = s_i / s_j
            (0 where the two slopes disagree in sign): the slopes' share of the jump between the
            particles that the reconstruction removes (Frontiere, Raskin & Owen 2017, sec. 2.3).
            Written as 4 s_i s_j / (s_i + s_j), the same number with one division."""
            result = 0.0
            if s_i * s_j > 0.0:
                result = 4.0 * s_i * s_j / (s_i + s_j)
            return result

        @ti.func
        def shock_factor(i, j):
            """The share of the reconstruction a pair keeps: 1 while the shock indicator s of
            every particle within the two supports (``store.shock_near``, :meth:`shock_pass`) stays
            below the threshold k (``sph.reconstruct_shock``), falling linearly to 0 at 2k.  In and
            next to a shock the viscosity then acts on the particles' own velocities as without
            reconstruction, which keeps the shock's jump, position and post-shock damping; in
            smooth or shearing flow s is far below k and the reconstruction removes the viscosity.
            The factor is symmetric in i and j, so the pair terms stay antisymmetric."""
            k = st.constant("reconstruct_shock")
            s = ti.max(st.shock_near[i], st.shock_near[j])
            return ti.min(ti.max(2.0 - s / k, 0.0), 1.0)

        @ti.func
        def reconstructed_w(i, j, dx, r, w, kept):
            """The pair's radial velocity w = v_ij . x_ij / r, less the share ``kept`` of the
            limited slopes' jump with the reconstruction (symmetric in i and j)."""
            w_r = w
            if ti.static(reconstruct):
                slopes = 0.0
                if kept > 0.0:  # next to a shock the slopes are not read at all
                    slopes = limited_sum(project(st.gradv[i], dx, r), project(st.gradv[j], dx, r))
                w_r = w - 0.5 * kept * slopes
            return w_r

        @ti.func
        def reconstructed_du(i, j, dx, kept):
            """u_i - u_j, less the share ``kept`` of the limited slopes' jump with the
            reconstruction (antisymmetric in i and j)."""
            du = st.up[i] - st.up[j]
            if ti.static(reconstruct):
                slopes = 0.0
                if kept > 0.0:
                    slopes = limited_sum(st.gradu[i].dot(dx), st.gradu[j].dot(dx))
                du -= 0.5 * kept * slopes
            return du

        return reconstructed_w, reconstructed_du, shock_factor

    def _gradient_pairs(self):
        """The integral approach's pair bodies: (moment_pair, moment_slope_pair, kernel_slope_pair)."""
        st, d, kernel = self.store, self.key.dim, self.kernel

        @ti.func
        def moment_pair(i, j, dx, r):
            """V_j x_ji x_ji^T W(r, H_i): one term of the integral approach's matrix tau_i."""
            out = ti.Vector([0.0] * (d * d))
            if 0.0 < r < st.h[i]:
                w = kernel.w(r, st.h[i]) * st.m[j] / st.rho[j]
                for a in ti.static(range(d)):
                    for b in ti.static(range(d)):
                        out[a * d + b] = w * dx[a] * dx[b]
            return out

        @ti.func
        def moment_slope_pair(i, j, dx, r):
            """One term of tau_i (:func:`moment_pair`) and of the slopes' two sums as moments
            V_j (f_j - f_i) x_ji W(r, H_i), f = v, u, which C_i turns into the integral approach's
            sum_j V_j (f_j - f_i) G_ij once tau_i is summed.  Layout: tau (d*d), then the moments
            of v (d*d) and of u (d)."""
            s = ti.static(d * d)
            out = ti.Vector([0.0] * (2 * d * d + d))
            if 0.0 < r < st.h[i]:
                w = kernel.w(r, st.h[i]) * (st.m[j] / st.rho[j])
                dv = st.vp[j] - st.vp[i]
                du = st.up[j] - st.up[i]
                for a in ti.static(range(d)):
                    for b in ti.static(range(d)):
                        out[a * d + b] = w * dx[a] * dx[b]
                        out[s + a * d + b] = -w * dv[a] * dx[b]
                    out[s + s + a] = -w * du * dx[a]
            return out

        @ti.func
        def kernel_slope_pair(i, j, dx, r):
            """V_j (v_j - v_i) (x) grad_i W(r, H_i) and V_j (u_j - u_i) grad_i W(r, H_i): the slopes
            with the kernel's gradient, for a particle whose tau_i cannot be inverted."""
            out = ti.Vector([0.0] * (d * d + d))
            if 0.0 < r < st.h[i]:
                g = (kernel.dw_dr(r, st.h[i]) / r * (st.m[j] / st.rho[j])) * dx
                dv = st.vp[j] - st.vp[i]
                for a in ti.static(range(d)):
                    for b in ti.static(range(d)):
                        out[a * d + b] = dv[a] * g[b]
                    out[d * d + a] = (st.up[j] - st.up[i]) * g[a]
            return out

        return moment_pair, moment_slope_pair, kernel_slope_pair

    @ti.kernel
    def density_pass(self, update_h: ti.i32, only_active: ti.i32, h_tol: ti.f64) -> (ti.f64, ti.f64, ti.i32):
        """One gather of the density sums; returns (max |H_new/H - 1|, max H, particles summed).

        With ``update_h`` each particle proposes a new H (Newton step, kept in ``store.h_next``
        as the next step's first guess); a particle whose proposal differs from H by ``h_tol`` or
        more is marked active and its proposal goes to ``store.scratch``, the others keep H there
        (the caller accepts scratch as H, so every particle of this pass sees the same H_j).
        With ``only_active`` just the active particles are summed again.
        """
        st = self.store
        form = self.form
        width = ti.static(form.density_width)
        residual = 0.0
        hmax = 0.0
        summed = 0
        for i in range(st.size()):
            ti.atomic_max(hmax, ti.cast(st.h[i], ti.f64))
            if only_active and self._h_active[i] == 0:
                continue
            summed += 1
            tot = self._density_gather(i, ti.Vector([0.0] * width))
            y = tot[0]
            form.finish_density(i, tot)
            st.divv[i] = tot[2] / y
            if ti.static(form.ncurl == 1):
                st.curl[i] = ti.abs(tot[3]) / y
            elif ti.static(form.ncurl == 3):
                st.curl[i] = ti.sqrt(tot[3] ** 2 + tot[4] ** 2 + tot[5] ** 2) / y
            c_i = form.sound_speed(i)
            st.cs[i] = c_i
            if ti.static(st.has_curl):
                st.balsara[i] = self.visc.balsara_factor(i, c_i)
            st.ngb[i] = ti.cast(tot[width - 1], ti.i32)
            if update_h:
                Hnew = form.newton_support(i, y, tot[1])
                change = ti.cast(ti.abs(Hnew / st.h[i] - 1.0), ti.f64)
                st.h_next[i] = Hnew
                st.scratch[i] = st.h[i]
                self._h_active[i] = ti.cast(0, ti.i8)
                if change >= h_tol:
                    st.scratch[i] = Hnew
                    self._h_active[i] = ti.cast(1, ti.i8)
                ti.atomic_max(residual, change)
            else:
                # fixed H, or the pass after an iteration that did not converge: the next step
                # starts from this H, not from a proposal that failed
                st.h_next[i] = st.h[i]
        return residual, hmax, summed

    @ti.kernel
    def continuity_pass(self) -> ti.i64:
        """The stiffened gases' d ln rho / dt after the force pass (sph.weight = continuity,
        :meth:`tisph.numerics.formulations.energy.EnergySPH.continuity_pair`); returns the lowest id of
        a stiffened-gas particle whose pressure is not positive, or -1."""
        st, form = self.store, self.form
        bad = ti.i64(NOT_FOUND)
        for i in range(st.size()):
            if not form.finish_continuity(i, self._liquid_rate_gather(i, ti.cast(0.0, st.real))):
                ti.atomic_min(bad, st.ids[i])
        out = ti.i64(-1)
        if bad != ti.i64(NOT_FOUND):
            out = bad
        return out

    @ti.kernel
    def continuous_h(self) -> ti.f64:
        """Raise every proposal H_i to max_j (H_j - r_ij) over its neighbours; returns max |H_new/H - 1|.

        With |grad H| <= 1 the support of a particle next to a wider one reaches across the
        contact, so its sums sample both sides (docs/energy-form.md).  One sweep is the whole
        envelope: a j with H_j - r_ij > 0 has r_ij < H_j, so every pair that could raise H_i
        is visited, and by the triangle inequality no chain of neighbours raises it further.
        """
        st = self.store
        for i in range(st.size()):
            st.scratch[i] = ti.max(st.h_next[i], self._continuity_gather(i, ti.cast(0.0, st.real)))
        residual = 0.0
        ti.loop_config(serialize=self.key.serial)
        for i in range(st.size()):
            st.h_next[i] = st.scratch[i]
            ti.atomic_max(residual, ti.cast(ti.abs(st.scratch[i] / st.h[i] - 1.0), ti.f64))
        return residual

    @ti.kernel
    def correction_pass(self, max_condition: ti.f64) -> ti.i32:
        """The integral approach's correction matrices C_i = tau_i^-1, tau_i = sum_j V_j x_ji x_ji^T
        W(r_ij, H_i) with V_j = m_j / rho_j of the density pass just done (Garcia-Senz, Cabezon &
        Escartin 2012, eq. 8); returns the particles whose tau_i is singular or whose condition
        number ||tau|| ||tau^-1|| / d (Frobenius norms) exceeds ``max_condition``: they keep the
        kernel gradient this step."""
        st = self.store
        d = ti.static(self.key.dim)
        fallbacks = 0
        for i in range(st.size()):
            tot = self._moment_gather(i, ti.Vector([0.0] * (d * d)))
            fallbacks += 1 - self._invert(i, tot, max_condition)
        return fallbacks

    @ti.func
    def _invert(self, i, tot, max_condition):
        """C_i from tau_i (the first d*d entries of ``tot``, row-major) into ``store.corr``; returns
        ``store.corr_ok[i]``: 1, or 0 where tau_i is singular or too badly conditioned."""
        st = self.store
        d = ti.static(self.key.dim)
        tau = ti.Matrix([[tot[a * d + b] for b in ti.static(range(d))] for a in ti.static(range(d))])
        det = tau.determinant()
        ok = 0
        c = ti.Vector([0.0] * (d * d))
        if det > 0.0:
            inv = tau.inverse()
            norm = ti.sqrt((tau * tau).sum())
            norm_inv = ti.sqrt((inv * inv).sum())
            if norm * norm_inv <= max_condition * d:
                ok = 1
                for a in ti.static(range(d)):
                    for b in ti.static(range(d)):
                        c[a * d + b] = inv[a, b]
        st.corr[i] = c
        st.corr_ok[i] = ti.cast(ok, ti.i8)
        return ok

    def correction_slope_pass(self, max_condition: float) -> int:
        """:meth:`correction_pass` and, in the same gather, the slopes of the reconstruction, grad v_i and
        grad u_i = sum_j V_j (f_j - f_i) G_ij with the integral approach's G_ij = C_i x_ji W(r_ij, H_i) (exact
        for linear fields; the kernel's gradient where C_i falls back, in a second gather for those few
        particles), summed as the moments of :func:`moment_slope_pair` and multiplied by C_i once it is known;
        returns the fallbacks.  From grad v_i the shock indicator

            s_i = max(0, -div v_i) H_i / c_i * B_i,   B_i = |div v_i|_- / (|div v_i|_- + |curl v_i|)

        a compression indicator, the compression rate per sound crossing of the support (Cullen & Dehnen 2010,
        MNRAS 408, 669, instead use the time derivative of div v), weighted by Balsara's (1995, J. Comput.
        Phys. 121, 357) share of compression in the velocity gradient, so that compression noise inside a
        shear layer does not count as a shock (B = 1 in 1D)."""
        if self.symmetric:
            self._clear_moments()
            self._visit_colours(1)
            return self._finish_moments(max_condition)
        return self._gather_correction_slope_pass(max_condition)

    @ti.kernel
    def _gather_correction_slope_pass(self, max_condition: ti.f64) -> ti.i32:
        st = self.store
        d = ti.static(self.key.dim)
        fallbacks = 0
        for i in range(st.size()):
            tot = self._moment_slope_gather(i, ti.Vector([0.0] * (2 * d * d + d)))
            fallbacks += 1 - self._slopes_from_moments(i, tot, max_condition)
        return fallbacks

    @ti.kernel
    def _clear_moments(self):
        ti.loop_config(serialize=self.key.serial)
        for i in range(self.store.size()):
            self.moments[i] = ti.Vector([0.0] * (2 * self.key.dim ** 2 + self.key.dim))

    @ti.kernel
    def _finish_moments(self, max_condition: ti.f64) -> ti.i32:
        fallbacks = 0
        for i in range(self.store.size()):
            fallbacks += 1 - self._slopes_from_moments(i, self.moments[i], max_condition)
        return fallbacks

    @ti.func
    def _slopes_from_moments(self, i, tot, max_condition):
        """C_i from tau_i, grad v_i and grad u_i from the moments (the kernel's gradient where C_i
        falls back) and the shock indicator s_i; returns whether C_i was inverted."""
        st = self.store
        d = ti.static(self.key.dim)
        s0 = ti.static(d * d)
        ok = self._invert(i, tot, max_condition)
        gv = ti.Vector([0.0] * (d * d))
        gu = ti.Vector([0.0] * d)
        if ok == 1:
            c = st.corr[i]
            for a in ti.static(range(d)):
                for b in ti.static(range(d)):
                    gv[a * d + b] = 0.0
                    for e in ti.static(range(d)):
                        gv[a * d + b] += c[b * d + e] * tot[s0 + a * d + e]
                for e in ti.static(range(d)):
                    gu[a] += c[a * d + e] * tot[s0 + s0 + e]
        else:
            kernel_slopes = self._kernel_slope_gather(i, ti.Vector([0.0] * (d * d + d)))
            for k in ti.static(range(d * d)):
                gv[k] = kernel_slopes[k]
            for k in ti.static(range(d)):
                gu[k] = kernel_slopes[d * d + k]
        st.gradv[i] = gv
        st.gradu[i] = gu
        divergence = 0.0
        for k in ti.static(range(d)):
            divergence += gv[k * d + k]
        rotation = 0.0  # |curl v| from the antisymmetric part of gv[a * d + b] = dv_a / dx_b
        if ti.static(d == 2):
            rotation = ti.abs(gv[2] - gv[1])
        elif ti.static(d == 3):
            rotation = ti.sqrt((gv[7] - gv[5]) ** 2 + (gv[2] - gv[6]) ** 2 + (gv[3] - gv[1]) ** 2)
        compression = ti.max(-divergence, 0.0)
        s = 0.0
        if compression > 0.0:  # (0, not 0/0, in a gas at rest with c = 0)
            s = compression * st.h[i] / st.cs[i] * (compression / (compression + rotation))
        st.shock[i] = s
        return ok

    @ti.kernel
    def shock_pass(self):
        """``store.shock_near``: the largest shock indicator within each particle's support, so
        that a pair next to a shock, where the flow already expands again, keeps the plain
        viscosity that damps the post-shock noise (:meth:`correction_slope_pass` first).

        Only indicators above the threshold k (``sph.reconstruct_shock``) are spread, from the
        few particles that carry one to the particles whose supports hold them: a pair keeps its
        whole reconstruction for any indicator up to k, so the smaller ones would change no pair.
        shock_near_i is then max(s_i, max {s_j > k : r_ij < H_i}), the support's largest indicator
        wherever that exceeds k."""
        st = self.store
        k = st.constant("reconstruct_shock")
        ti.loop_config(serialize=self.key.serial)
        for i in range(st.size()):
            st.shock_near[i] = st.shock[i]
        for j in range(st.size()):
            if st.shock[j] > k:
                self._shock_spread(j, 0.0)

    def force_pass(self) -> None:
        """The pair forces, du/dt and signal velocities: a gather from both sides of every pair, or
        with ``force_pass = symmetric`` each pair once, colour by colour (tisph.numerics.colouring)."""
        if self.symmetric:
            self._clear_forces()
            self._visit_colours(0)
        else:
            self._gather_force_pass()

    @ti.kernel
    def _clear_forces(self):
        """Zero sums for the symmetric force pass; the signal velocity starts at 2 c_i, the floor the
        gather applies at its end (a maximum: the same number either way)."""
        st = self.store
        ti.loop_config(serialize=self.key.serial)
        for i in range(st.size()):
            st.acc[i] = ti.Vector([0.0] * self.key.dim)
            st.udot[i] = 0.0
            st.vsig[i] = 2.0 * st.cs[i]

    def _visit_colours(self, which: int) -> None:
        """A symmetric pass, colour by colour (tisph.numerics.colouring): which = 0 the force, 1 the
        matrices and slopes."""
        first = 0
        for blocks in self.colouring.update():
            if blocks:
                self._colour_blocks(first, first + blocks, max(1, -(-_SPREAD_ITERATIONS // blocks)), which)
            first += blocks

    @ti.kernel
    def _colour_blocks(self, first: ti.i32, last: ti.i32, spread: ti.i32, which: ti.template()):
        """The blocks first..last-1 of one colour (tisph.numerics.colouring) in parallel, each
        block's cells and their particles in order: their pairs with every j > i, both shares
        (:func:`tisph.numerics.symmetric_force.symmetric_force_body`, or with ``which`` = 1
        :func:`tisph.numerics.symmetric_slopes.symmetric_moment_body`).  Each block is ``spread``
        iterations of the loop, the first doing its work: Taichi's CPU backend hands a parallel
        loop to its threads in blocks of iterations, so a loop over a colour's few blocks alone
        would run on one thread."""
        col = self.colouring
        d = ti.static(self.key.dim)
        for s in range(first * spread, last * spread):
            if s % spread != 0:
                continue
            lo = col.lo[s // spread]
            hi = col.hi[s // spread]
            if ti.static(d == 1):
                for c0 in range(lo[0], hi[0]):
                    self._symmetric_cell(c0, which)
            elif ti.static(d == 2):
                for c0 in range(lo[0], hi[0]):
                    for c1 in range(lo[1], hi[1]):
                        self._symmetric_cell(c0 * self.grid.ncell[None][1] + c1, which)
            else:
                for c0 in range(lo[0], hi[0]):
                    for c1 in range(lo[1], hi[1]):
                        for c2 in range(lo[2], hi[2]):
                            row = c0 * self.grid.ncell[None][1] + c1
                            self._symmetric_cell(row * self.grid.ncell[None][2] + c2, which)

    @ti.func
    def _symmetric_cell(self, c, which: ti.template()):
        """The particles of cell c in order, each with its half gather, its own share added last."""
        st, grid = self.store, self.grid
        d = ti.static(self.key.dim)
        for i in range(grid.cell_start[c], grid.cell_start[c + 1]):
            if ti.static(which == 0):
                tot = self._half_force_gather(i, ti.Vector([0.0] * (d + 2)))
                a = ti.Vector([0.0] * d)
                for k in ti.static(range(d)):
                    a[k] = tot[k]
                st.acc[i] = st.acc[i] + a
                st.udot[i] = st.udot[i] + tot[d]
                st.vsig[i] = ti.max(st.vsig[i], tot[d + 1])
            else:
                self.moments[i] = self.moments[i] + self._half_moment_gather(
                    i, ti.Vector([0.0] * (2 * d * d + d)))

    @ti.kernel
    def _gather_force_pass(self):
        st = self.store
        d = ti.static(self.key.dim)
        for i in range(st.size()):
            tot = self._force_gather(i, ti.Vector([0.0] * (d + 2)))
            a = ti.Vector([0.0] * d)
            for k in ti.static(range(d)):
                a[k] = tot[k]
            st.acc[i] = a
            st.udot[i] = tot[d]
            st.vsig[i] = ti.max(tot[d + 1], 2.0 * st.cs[i])


#: Loop iterations a colour of the symmetric force pass spreads its blocks over (at least): 8 of
#: the CPU backend's blocks of 512 iterations, so that every thread gets blocks.
_SPREAD_ITERATIONS = 4096

MIN_CAPACITY = 4096
"""Particles a new engine holds at least: every small run (the tests, the tiny rungs of a ladder,
a quick look at a scene) of one key then shares one engine, and, since Taichi's offline cache
keys a kernel by its fields' sizes too, one cache entry across processes.  Larger runs get an
engine of exactly their size (about 1 MB of fields per 4096 particles in 2D at f64)."""


@dataclass
class PoolStats:
    """Engines built (each one a compilation, or an offline-cache load) and runs served."""

    built: int = 0
    reused: int = 0
    build_seconds: float = 0.0


_engines: Dict[EngineKey, List[Engine]] = {}
stats = PoolStats()
"""Counters of this process's engine pool (tests assert on ``built``)."""


def _free(key: EngineKey, n: int):
    fitting = [e for e in _engines.get(key, ()) if not e.in_use and e.capacity >= n]
    return min(fitting, key=lambda e: e.capacity) if fitting else None


def acquire(key: EngineKey, n: int, capacity: int = 0) -> Engine:
    """A free engine of ``key`` with room for ``n`` particles, marked in use; built if none is free.

    A new engine holds ``max(n, capacity, MIN_CAPACITY)`` particles: pass the largest count of a
    series of runs (a convergence ladder) as ``capacity`` so that every run of the series fits the
    first engine.
    """
    engine = _free(key, n)
    if engine is None and any(e.in_use for e in _engines.get(key, ())):
        gc.collect()  # a finished run caught in a reference cycle still holds its engine
        engine = _free(key, n)
    if engine is None:
        t0 = time.perf_counter()
        engine = Engine(key, max(int(n), int(capacity), MIN_CAPACITY))
        _engines.setdefault(key, []).append(engine)
        stats.built += 1
        stats.build_seconds += time.perf_counter() - t0
        log.info("engine %d built (its kernels compile on first use) for %s, capacity %d", stats.built, key,
                 engine.capacity)
    else:
        stats.reused += 1
    engine.in_use = True
    return engine


def release(engine: Engine) -> None:
    """Make ``engine`` free for the next run of its key."""
    engine.in_use = False

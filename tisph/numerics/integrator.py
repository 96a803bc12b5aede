"""Kick-drift-kick leapfrog with a global time step, time-step criteria and energy guards.

One step of length dt from synchronised (x, v, u, acc, udot):

    kick   v <- v + acc dt/2,  u <- u + udot dt/2          (guarded)
    drift  x <- x + v dt;  predict vp = v + acc dt/2, up = u + udot dt/2,
           H <- H' exp(-div v dt / d)  (continuity, as the h-iteration's first guess, from the
           Newton proposal H' of the last density pass)
    (new density and forces from x, vp, up)
    kick   v <- v + acc dt/2,  u <- u + udot dt/2          (guarded)

With sph.weight = continuity a stiffened gas's volume is kicked with u, V <- V exp(-(d ln rho/dt)
dt/2), and its density predicted as up is (:meth:`Leapfrog.predict_densities`; docs/materials.md).

Time step: dt = min_i min(C_cfl h_i / vsig_i, C_acc sqrt(h_i / |a_i|)), h_i = H_i / 2 and vsig_i
the largest pair signal velocity (at least 2 c_i).

Guards (each counted, with the id of the lowest particle where it first fired):
``kick_limit`` - a half kick may lower u by at most a factor 1/sqrt(2), so u cannot fall by more
than half in one step; ``u_floor`` - u is kept above a floor.
"""
import math
from typing import Optional

import numpy as np
import taichi as ti

from tisph import backend
from tisph.numerics.particles import ParticleStore

GUARD_NAMES = ("kick_limit", "u_floor")
#: What each guard did, for its warning (the module docstring has the rule).
GUARD_MEANING = {"kick_limit": "a half kick would have lowered u by more than a factor 1/sqrt(2)",
                 "u_floor": "u fell to the energy floor"}
#: The "no particle" of the kernels that return the lowest id of a bad particle.
NOT_FOUND = 2 ** 62


class InstabilityError(RuntimeError):
    """The state became non-finite or unphysical; the message names step, time and particle."""


@ti.data_oriented
class Leapfrog:
    """The integrator of one store.  ``guard`` is compiled in; the time-step factors and the
    energy floor are run constants of the store, set by :meth:`configure`, so one compiled
    integrator serves any run."""

    def __init__(self, store: ParticleStore, *, cfl: float = 0.3, acc_cfl: float = 0.3,
                 u_floor: float = 0.0, guard: bool = True, serial: Optional[bool] = None):
        self.store = store
        self.dim = store.dim
        self.guard = bool(guard)
        self.guard_count = ti.field(ti.i64, len(GUARD_NAMES))
        self._big = 1e300 if store.real == ti.f64 else 1e30
        # small runs: serial loops launch faster (compiled in)
        self.serial = backend.serial_loops(store.capacity) if serial is None else bool(serial)
        # sph.weight = continuity: the stiffened gases' volumes are integrated with u (compiled in)
        self.continuity = store.rho_rate is not None
        self.configure(cfl=cfl, acc_cfl=acc_cfl, u_floor=u_floor)

    def configure(self, *, cfl: float, acc_cfl: float, u_floor: float) -> None:
        """Set the CFL and acceleration factors and the energy floor, and zero the guard counters."""
        self.cfl = float(cfl)
        self.acc_cfl = float(acc_cfl)
        self.u_floor = float(u_floor)
        self.store.set_constants(cfl=self.cfl, acc_cfl=self.acc_cfl, u_floor=self.u_floor)
        self._reset_guards()

    @ti.func
    def _guarded(self, u_old, du):
        u_new = u_old + du
        if ti.static(self.guard):
            lim = u_old * ti.static(1.0 / math.sqrt(2.0))
            if u_new < lim:
                u_new = lim
                ti.atomic_add(self.guard_count[0], 1)
            floor = self.store.constant("u_floor")
            if u_new < floor:
                u_new = floor
                ti.atomic_add(self.guard_count[1], 1)
        return u_new

    @ti.func
    def _kick_volume(self, i, half_dt):
        """A stiffened gas's integrated volume (sph.weight = continuity) kicked by half_dt along its
        d ln rho / dt, V <- V exp(-rate half_dt), positive by construction, and rho = m / V; returns
        whether V is finite and positive."""
        st = self.store
        ok = True
        if st.material_constant(i, "gamma_p_inf") > 0.0:
            V = st.volume[i] * ti.exp(-st.rho_rate[i] * half_dt)
            st.volume[i] = V
            st.rho[i] = st.m[i] / V
            ok = V > 0.0 and V < self._big
        return ok

    @ti.kernel
    def predict_densities(self, ahead: ti.f64):
        """The stiffened gases' densities predicted ``ahead`` of their volumes (sph.weight =
        continuity), rho = m / V exp(rate ahead), as up is u predicted: after the neighbour grid's sort
        (which carries V and the rate, not rho), before the density pass."""
        st = self.store
        for i in range(st.size()):
            if st.material_constant(i, "gamma_p_inf") > 0.0:
                st.rho[i] = st.m[i] / st.volume[i] * ti.exp(st.rho_rate[i] * ahead)

    @ti.kernel
    def kick_drift(self, dt: ti.f64, predict_h: ti.i32, dt_ratio: ti.f64) -> ti.i64:
        """Opening half kick, drift (with periodic wrap) and the prediction to the new time;
        returns the lowest id of a particle whose state the neighbour grid cannot take (a
        non-finite position, velocity or u, or a support radius not finite, not positive or
        reaching half the box), or -1: the step stops there, before the grid is built.

        With ``predict_h`` the first guess of each support radius for the new step is
        extrapolated from the last two steps' Newton proposals (log-linear, ``dt_ratio`` = this
        dt over the previous one): H = h_next (h_next / h_prev)^dt_ratio.  The proposals follow
        the summation's own fixed point, so their history predicts it better than the continuity
        equation's H = h_next exp(-div v dt / d), which is used where there is no usable history
        (the first step, the first after a restart from an older snapshot, dt_ratio outside (0, 2]).
        The history h_prev is carried with the particles and saved in snapshots.
        """
        st = self.store
        bad = ti.i64(NOT_FOUND)
        half_box = st.box_length[None][0]
        for k in ti.static(range(1, self.dim)):
            half_box = ti.min(half_box, st.box_length[None][k])
        half_box *= 0.5
        ti.loop_config(serialize=self.serial)
        for i in range(st.size()):
            v = st.v[i] + st.acc[i] * (0.5 * dt)
            u = self._guarded(st.u[i], st.udot[i] * (0.5 * dt))
            x = st.x[i] + v * dt
            ok = u > 0.0 and u < self._big
            for k in ti.static(range(self.dim)):
                L = st.box_length[None][k]
                x[k] -= L * ti.floor(x[k] / L)
                if x[k] >= L:  # x a hair below 0 rounds to L
                    x[k] -= L
                ok = ok and x[k] >= 0.0 and x[k] < L and ti.abs(v[k]) < self._big  # False for NaN
            st.x[i] = x
            st.v[i] = v
            st.u[i] = u
            st.vp[i] = v + st.acc[i] * (0.5 * dt)
            st.up[i] = self._guarded(u, st.udot[i] * (0.5 * dt))
            if ti.static(self.continuity):
                ok = ok and self._kick_volume(i, 0.5 * dt)
            if predict_h:
                h_new = st.h_next[i]
                h_old = st.h_prev[i]
                st.h_prev[i] = h_new
                if h_old > 0.0 and dt_ratio > 0.0 and dt_ratio <= 2.0:
                    # clamped to a factor 1.25 per step: a history that jumps is not a trend
                    lim = ti.static(math.log(1.25))
                    growth = ti.min(ti.max(ti.log(h_new / h_old) * dt_ratio, -lim), lim)
                    st.h[i] = h_new * ti.exp(growth)
                else:
                    st.h[i] = h_new * ti.exp(-st.divv[i] * dt / ti.static(self.dim))
            if not (ok and st.h[i] > 0.0 and st.h[i] < half_box):
                ti.atomic_min(bad, st.ids[i])
        bad_out = ti.i64(-1)
        if bad != ti.i64(NOT_FOUND):
            bad_out = bad
        return bad_out

    @ti.kernel
    def _close(self, half_dt: ti.f64) -> (ti.f64, ti.i64, ti.i64):
        """Closing half kick, synchronisation (vp = v, up = u), state check and the next time step.

        Returns (next dt, lowest id of a particle with a non-finite or non-positive state or -1,
        total guard activations so far).
        """
        st = self.store
        dt_next = ti.cast(self._big, ti.f64)
        bad = ti.i64(NOT_FOUND)
        ti.loop_config(serialize=self.serial)
        for i in range(st.size()):
            v = st.v[i] + st.acc[i] * half_dt
            u = self._guarded(st.u[i], st.udot[i] * half_dt)
            st.v[i] = v
            st.u[i] = u
            st.vp[i] = v
            st.up[i] = u
            ok = u > 0.0 and u < self._big
            if ti.static(self.continuity):
                ok = ok and self._kick_volume(i, half_dt)
            for k in ti.static(range(self.dim)):
                ok = ok and ti.abs(st.x[i][k]) < self._big and ti.abs(v[k]) < self._big
            if not ok:
                ti.atomic_min(bad, st.ids[i])
            hc = 0.5 * st.h[i]
            dt_i = st.constant("cfl") * hc / st.vsig[i]
            a = st.acc[i].norm()
            if a > 0.0:
                dt_i = ti.min(dt_i, st.constant("acc_cfl") * ti.sqrt(hc / a))
            ti.atomic_min(dt_next, ti.cast(dt_i, ti.f64))
        total = ti.i64(0)
        for g in ti.static(range(len(GUARD_NAMES))):
            total += self.guard_count[g]
        bad_out = ti.i64(-1)
        if bad != ti.i64(NOT_FOUND):
            bad_out = bad
        return dt_next, bad_out, total

    def close(self, half_dt: float) -> tuple:
        """Closing half kick; returns (next dt, bad particle id or -1, total guard activations)."""
        r = self._close(half_dt)
        return float(r[0]), int(r[1]), int(r[2])

    @ti.kernel
    def _reset_guards(self):
        for g in ti.static(range(len(GUARD_NAMES))):
            self.guard_count[g] = 0

    def guard_counts(self) -> dict:
        counts = self.guard_count.to_numpy()
        return {name: int(c) for name, c in zip(GUARD_NAMES, counts)}

    def report_bad(self, bad_id: int, step: int, time: float) -> None:
        """Raise InstabilityError naming step, time and the particle ``bad_id`` and what is wrong."""
        a = self.store.arrays(("ids", "u", "x", "v", "h"))
        k = int(np.flatnonzero(a["ids"] == bad_id)[0])
        u = float(a["u"][k])
        x = a["x"].reshape(len(a["ids"]), -1)[k]
        v = a["v"].reshape(len(a["ids"]), -1)[k]
        h = float(a["h"][k])
        half_box = 0.5 * float(np.min(self.store.box_length.to_numpy()[:self.dim]))
        if not math.isfinite(u):
            what = f"u = {u!r}"
        elif u <= 0.0:
            what = f"u = {u:.6g} is not positive"
        elif not (np.all(np.isfinite(x)) and np.all(np.isfinite(v)) and np.all(np.abs(v) < self._big)):
            what = f"non-finite position {x.tolist()} or velocity {v.tolist()}"
        elif not (0.0 < h < half_box):
            what = f"support radius H = {h!r} outside (0, {half_box:g}), half the box"
        elif self.continuity and not 0.0 < float(self.store.volume.to_numpy()[k]) < self._big:
            V = float(self.store.volume.to_numpy()[k])
            what = f"integrated volume V = {V!r} (sph.weight = continuity)"
        else:
            what = f"position {x.tolist()} outside the box"
        raise InstabilityError(f"unstable at step {step}, t = {time:.6g}: particle {bad_id}: {what}")

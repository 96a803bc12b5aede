"""One SPH run: an engine of compiled kernels (:mod:`tisph.numerics.engine`), borrowed for the run, and
the schedule of its passes.

Each step: neighbour grid, density passes, force pass, closing kick.  The density sums are
iterated with Newton updates of H_i until max_i |H_new / H - 1| < ``h_tol`` (the smoothing
length consistent with the formulation's volume element, docs/energy-form.md); passes after the
first sum only the particles whose H is still moving (``h_iterate_all`` sums all of them every
pass); with ``h_continuous`` each proposal is raised to max_j (H_j - r_ij) so H varies by at most
1 per unit length (docs/energy-form.md).
"""
import logging
import math
import time as _time
import weakref
from dataclasses import asdict, dataclass, field
from typing import Optional

import numpy as np

from tisph import backend
from tisph.numerics import engine as engines
from tisph.numerics.config import H_FROM, SimConfig  # noqa: F401 (imported from here by callers)
from tisph.numerics.eos import per_particle
from tisph.numerics.integrator import GUARD_MEANING, GUARD_NAMES, InstabilityError
from tisph.numerics.neighbours import GridError
from tisph.numerics.phase import phase_weights
from tisph.numerics.state import OPTIONAL, ParticleState

log = logging.getLogger(__name__)

_PARTIAL_H_PASSES = 4
"""Density passes per step after which every particle is summed again.  The symmetrised kernel
couples neighbours' H, so where many particles are far from convergence (a strong blast) the
frozen, converged particles can stall the others just above h_tol; full passes then take over."""


@dataclass
class RunStats:
    steps: int = 0
    density_passes: int = 0
    density_sums: int = 0  # particles summed over all density passes (later passes sum only some)
    h_unconverged_steps: int = 0
    min_dt: float = math.inf
    guards: dict = field(default_factory=lambda: {g: 0 for g in GUARD_NAMES})
    guard_first: dict = field(default_factory=dict)
    gradient_fallbacks: int = 0  # particle-steps whose correction matrix fell back to the kernel gradient
    seconds: dict = field(default_factory=lambda: {"neighbours": 0.0, "density": 0.0,
                                                   "force": 0.0, "integrate": 0.0})


class Simulation:
    """A run of one formulation on one initial state.

    The compiled kernels come from a shared engine (:mod:`tisph.numerics.engine`): the first run of a kind
    in a process compiles them (or loads them from Taichi's offline cache), later runs reuse
    them.  The engine is this run's alone until :meth:`close` or until the Simulation is
    garbage-collected.  ``capacity`` sizes a newly built engine for more particles than this
    run has, so that larger runs of the same kind reuse it.
    """

    def __init__(self, state: ParticleState, config: SimConfig, *, track_candidates: bool = False,
                 capacity: int = 0):
        config.validate()
        if backend.active() is None:
            backend.init()
        self.config = config
        self.dim = state.dim
        self.n = state.n
        self.box = tuple(float(b) for b in state.box)
        curl = config.balsara and config.alpha > 0.0
        if curl and self.dim == 1:
            raise ValueError("the Balsara switch applies in 2D and 3D only")
        self._check_state(state)
        engine = engines.acquire(engines.EngineKey.of(config, self.dim, self.n, track_candidates),
                                 self.n, capacity)
        self._release = weakref.finalize(self, engines.release, engine)
        try:
            u_floor = config.u_floor if config.u_floor >= 0 else 1e-10 * float(np.min(state.u))
            engine.configure(config, state, u_floor)
        except Exception:
            self._release()
            raise
        self.engine = engine
        self.store = engine.store
        self.kernel = engine.kernel
        self.form = engine.form
        self.viscous = engine.key.viscous
        self.visc = engine.visc
        self.cond = engine.cond
        self.integrator = engine.integrator
        self.grid = engine.grid
        self._dt_next = math.nan
        self._dt_first = None
        self._dt_prev = 0.0  # the last step's dt, for the smoothing-length predictor (0: none)
        self._h_fail_run = 0
        self._guard_total = 0
        self.stats = RunStats()
        self.time = float(state.time)
        self._initialised = False
        self.initial_totals = None

    def close(self) -> None:
        """Give the engine back for the next run (done on garbage collection anyway); the
        Simulation cannot be used afterwards."""
        self._release()
        for name in ("engine", "store", "form", "visc", "cond", "integrator", "grid"):
            setattr(self, name, None)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- input checks -----------------------------------------------------------------------
    def _check_state(self, state: ParticleState) -> None:
        for name in ("x", "v", "m", "u", "h"):
            if not np.all(np.isfinite(getattr(state, name))):
                raise ValueError(f"initial {name} has non-finite values")
        if np.any(state.m <= 0):
            raise ValueError(f"masses must be positive (min {state.m.min():.4g})")
        if np.any(state.u <= 0):
            raise ValueError(f"internal energies must be positive (min {state.u.min():.4g})")
        if np.any(state.h <= 0):
            raise ValueError(f"support radii must be positive (min {state.h.min():.4g})")
        if self.config.volume_weight != "energy" and state.volume is None:
            raise ValueError(f"sph.weight = {self.config.volume_weight} starts from the particle volumes of "
                             f"the initial state, and this one has none (its initial conditions give none)")
        if state.volume is not None and not np.all(state.volume > 0):
            raise ValueError(f"particle volumes must be positive (min {state.volume.min():.4g})")
        materials = len(self.config.material_table)
        if self.config.multi_material and state.material is None:
            raise ValueError(f"the run has {materials} materials but the state carries no material ids")
        if state.material is not None and not np.all((state.material >= 0) & (state.material < materials)):
            bad = state.material[(state.material < 0) | (state.material >= materials)][0]
            raise ValueError(f"material id {bad} has no entry in the run's material table "
                             f"(materials 0 to {materials - 1})")
        if state.h.max() >= 0.5 * float(np.min(state.box)):
            # the neighbour grid's limit (tisph.numerics.neighbours), caught before anything runs or is
            # written
            raise ValueError(f"a support radius ({state.h.max():.4g}) reaches half the periodic box "
                             f"({float(np.min(state.box)):.4g}): too few particles for this kernel and eta")

    # -- passes -----------------------------------------------------------------------------
    def _neighbours(self) -> None:
        t0 = _time.perf_counter()
        self.grid.build()
        self.stats.seconds["neighbours"] += _time.perf_counter() - t0

    def _density(self) -> None:
        t0 = _time.perf_counter()
        cfg = self.config
        if cfg.fixed_h:
            _, hmax, summed = self.engine.density_pass(0, 0, cfg.h_tol)
            self.stats.density_passes += 1
            self.stats.density_sums += int(summed)
        else:
            converged = False
            for it in range(cfg.h_max_iter):
                # passes 2 to _PARTIAL_H_PASSES sum only the particles whose H moved.  With the
                # gather (grad-h) sums that is exact; with the symmetrised kernel the others keep
                # sums over their neighbours' previous H_j (a few 1e-3 of rho at h_tol 1e-3 on a
                # strongly disordered state, tests/test_engine.py; h_iterate_all avoids it)
                # (h_continuous: every pass, since raising one H moves its neighbours' sums)
                partial = 1 if (0 < it < _PARTIAL_H_PASSES and not cfg.h_iterate_all
                                and not cfg.h_continuous) else 0
                residual, hmax, summed = self.engine.density_pass(1, partial, cfg.h_tol)
                if cfg.h_continuous:
                    residual = self.engine.continuous_h()
                self.stats.density_passes += 1
                self.stats.density_sums += int(summed)
                if residual < cfg.h_tol:
                    converged = True
                    break
                self.grid.update_reach(accept_h=True)
            if converged:
                self._h_fail_run = 0
            else:
                self.stats.h_unconverged_steps += 1
                self._h_fail_run += 1
                if self.stats.h_unconverged_steps == 1:
                    log.warning("smoothing lengths not converged to %.1e after %d passes (residual %.2e) "
                                "at step %d, t = %.6g", cfg.h_tol, cfg.h_max_iter, residual,
                                self.stats.steps, self.time)
                if self._h_fail_run >= cfg.h_fail_steps:
                    raise InstabilityError(
                        f"unstable at step {self.stats.steps}, t = {self.time:.6g}: smoothing lengths "
                        f"did not converge in {self._h_fail_run} consecutive steps (residual {residual:.2e})")
                _, hmax, summed = self.engine.density_pass(0, 0, cfg.h_tol)
                self.stats.density_passes += 1
                self.stats.density_sums += int(summed)
        if hmax >= 0.5 * min(self.box):
            raise GridError(f"a support radius ({hmax:.4g}) reaches half the periodic box "
                            f"({min(self.box):.4g}) at t = {self.time:.6g}: too few particles for this "
                            "kernel and eta")
        self.stats.seconds["density"] += _time.perf_counter() - t0

    def _forces(self) -> None:
        t0 = _time.perf_counter()
        if self.config.uses_correction:
            if self.config.reconstruct == "linear":
                fallbacks = self.engine.correction_slope_pass(self.config.gradient_condition)
            else:
                fallbacks = self.engine.correction_pass(self.config.gradient_condition)
            if fallbacks and not self.stats.gradient_fallbacks:
                log.warning("%d correction matrices fell back to the kernel gradient at step %d, t = %.6g",
                            fallbacks, self.stats.steps, self.time)
            self.stats.gradient_fallbacks += fallbacks
            self.stats.guards["gradient_fallback"] = self.stats.gradient_fallbacks
        if self.config.reconstruct == "linear":
            self.engine.shock_pass()
        self.engine.force_pass()
        self.stats.seconds["force"] += _time.perf_counter() - t0

    def _update_volumes(self, step: int = 0) -> None:
        """The stored volumes of the lagged and the pressure weights after the force pass, from this
        pass; with the continuity weight the stiffened gases' d ln rho / dt, stopping where one's
        pressure is not positive in the step ``step`` being taken (docs/materials.md)."""
        if self.config.volume_weight in ("lagged", "pressure"):
            self.engine.form.update_volumes()
        elif self.config.volume_weight == "continuity":
            bad = self.engine.continuity_pass()
            if bad >= 0:
                self._report_liquid(bad, step)

    def _report_liquid(self, bad_id: int, step: int) -> None:
        """InstabilityError naming the stiffened-gas particle ``bad_id`` whose pressure (its equation
        of state's at its integrated density, or the smoothed y_i) is not positive, as the integrator
        names a bad particle (the step being taken, the time it started at)."""
        a = self.store.arrays(("ids", "rho", "up", "P", "material"))
        k = int(np.flatnonzero(a["ids"] == bad_id)[0])
        own = float(self.config.material_table[int(a["material"][k])].pressure(a["rho"][k], a["up"][k]))
        raise InstabilityError(
            f"unstable at step {step}, t = {self.time:.6g}: particle {bad_id}: a stiffened gas's "
            f"pressure is not positive (P = {own:.6g} from its equation of state at rho = {a['rho'][k]:.6g}, "
            f"smoothed y = {float(a['P'][k]):.6g}), which sph.weight = continuity cannot take")

    def _iterate_weights(self) -> None:
        """sph.weight_iterations further density passes, each from the volumes of the last."""
        for _ in range(self.config.weight_iterations):
            self.engine.form.update_volumes()
            self._density()

    def _close(self, half_dt: float) -> None:
        dt_next, bad, guard_total = self.integrator.close(half_dt)
        if bad >= 0:
            self.integrator.report_bad(bad, self.stats.steps, self.time)
        if guard_total != self._guard_total:
            counts = self.integrator.guard_counts()
            for name, count in counts.items():
                if count > self.stats.guards.get(name, 0) and name not in self.stats.guard_first:
                    self.stats.guard_first[name] = {"step": self.stats.steps, "time": self.time}
                    log.warning("%s: guard %s fired at step %d, t = %.6g (%s; summary.json counts it under "
                                "guards, a run that keeps firing it is under-resolved)",
                                self.config.formulation, name, self.stats.steps, self.time,
                                GUARD_MEANING[name])
            if self.config.uses_correction:
                counts["gradient_fallback"] = self.stats.gradient_fallbacks
            self.stats.guards = counts
            self._guard_total = guard_total
        self._dt_next = dt_next

    def initialise(self) -> None:
        """Sort, solve smoothing lengths and compute the forces of the initial state.

        With ``h_from = phase`` the phase weights come from the pressures and energies of this
        first solution (tisph.numerics.phase; with several materials from (gamma_i - 1) u_i),
        after which H is solved again with them.
        """
        self._neighbours()
        if self.config.volume_weight == "continuity":
            self.integrator.predict_densities(0.0)
        self._density()
        self._iterate_weights()
        if self.store.kappa is not None:
            a = self.store.arrays(("u", "P", "material"))
            w = a["u"]
            if "material" in a:  # at equal pressure rho_i / rho_j = (gamma_j - 1) u_j / ((gamma_i - 1) u_i)
                w = w * per_particle(self.config.material_table, a["material"], "gamma_minus_1", self.n)
            self.store.put("kappa", phase_weights(w, a["P"], self.config.h_phase_max))
            self._density()
        self._forces()
        self._update_volumes()
        self._close(0.0)
        self._initialised = True
        self.initial_totals = self.totals()

    def timestep(self) -> float:
        """The CFL / acceleration time step of the current state."""
        if not self._initialised:
            self.initialise()
        return self._dt_next

    def step(self, dt: Optional[float] = None) -> float:
        """Advance one kick-drift-kick step (of the CFL step unless ``dt`` is given); returns dt."""
        if not self._initialised:
            self.initialise()
        if dt is None:
            dt = self._dt_next
        if not (math.isfinite(dt) and dt > 0.0):
            raise InstabilityError(f"time step collapsed at step {self.stats.steps}, t = {self.time:.6g}: "
                                   f"dt = {dt!r}")
        if self._dt_first is None:
            self._dt_first = dt
        elif dt < self.config.dt_collapse * self._dt_first and dt < self._dt_next * (1 + 1e-12):
            raise InstabilityError(
                f"time step collapsed at step {self.stats.steps}, t = {self.time:.6g}: dt = {dt:.3e}, "
                f"{dt / self._dt_first:.1e} of the first step")
        t0 = _time.perf_counter()
        ratio = dt / self._dt_prev if self._dt_prev > 0.0 else 0.0
        bad = self.integrator.kick_drift(dt, 0 if self.config.fixed_h else 1, ratio)
        if bad >= 0:  # before the neighbour grid, which cannot take it; the step it was taking
            self.integrator.report_bad(bad, self.stats.steps + 1, self.time)
        self._dt_prev = dt
        self.stats.seconds["integrate"] += _time.perf_counter() - t0
        self._neighbours()
        if self.config.volume_weight == "continuity":
            self.integrator.predict_densities(0.5 * dt)
        self._density()
        self._iterate_weights()
        if self.visc is not None:
            # backward Euler over the step with this density pass's div v and c (new time level)
            self.visc.evolve(dt)
        self._forces()
        self._update_volumes(self.stats.steps + 1)
        t0 = _time.perf_counter()
        self.time += dt
        self.stats.steps += 1
        self.stats.min_dt = min(self.stats.min_dt, dt)
        self._close(0.5 * dt)
        self.stats.seconds["integrate"] += _time.perf_counter() - t0
        return dt

    # -- host-side views --------------------------------------------------------------------
    def state(self) -> ParticleState:
        """Synchronised host state, sorted by particle id."""
        return self.store_state().sorted_by_id()

    def store_state(self) -> ParticleState:
        """Synchronised host state in the store's current (cell) order.

        The next step's stable counting sort starts from this order, and every gather sums in
        it, so a restart must load the particles in this order to repeat the run bit for bit.
        """
        a = self.store.arrays(("x", "v", "m", "u", "h", "ids") + OPTIONAL)  # the optional ones it holds
        return ParticleState(x=a["x"].reshape(self.n, self.dim), v=a["v"].reshape(self.n, self.dim),
                             m=a["m"], u=a["u"], h=a["h"], box=np.array(self.box), ids=a["ids"],
                             time=self.time, **{name: a.get(name) for name in OPTIONAL})

    # -- restart ------------------------------------------------------------------------------
    def _restart_field_names(self) -> tuple:
        """The store's fields beyond the state that snapshots hold and restarts read back
        (role "derived", tisph.numerics.fields), the formulation's own included."""
        return tuple(f.name for f in self.store.particle_fields if f.role == "derived")

    def _saved_fields(self) -> tuple:
        """The formulation's own fields that snapshots hold."""
        return tuple(f.name for f in self.form.particle_fields if f.role == "derived")

    def restart_data(self) -> tuple:
        """(fields, scalars): what the next step needs beyond :meth:`store_state`, in store order.

        The opening kick uses the previous force pass's acc and udot (computed from the
        predicted vp, up, so not recomputable from the synchronised state), the smoothing-length
        prediction uses div v, and the next dt, the collapse check, the guard counters and the
        grid schedule carry over.  rho, P, q and ngb come along so a restored run reports the
        same diagnostics before its first step.
        """
        fields = self.store.arrays(self._restart_field_names())  # vectors (n, d)
        t0 = self.initial_totals
        scalars = {"n": self.n, "initialised": self._initialised, "time": self.time, "dt_next": self._dt_next,
                   "dt_first": self._dt_first, "dt_prev": self._dt_prev, "h_fail_run": self._h_fail_run,
                   "u_floor": self.integrator.u_floor, "grid": self.grid.schedule_state(),
                   "stats": {"steps": self.stats.steps, "density_passes": self.stats.density_passes,
                             "density_sums": self.stats.density_sums,
                             "h_unconverged_steps": self.stats.h_unconverged_steps,
                             "min_dt": self.stats.min_dt, "guards": dict(self.stats.guards),
                             "guard_first": dict(self.stats.guard_first)},
                   "initial_totals": None if t0 is None else {
                       k: (np.asarray(v).tolist() if k == "momentum" else float(v)) for k, v in t0.items()}}
        return fields, scalars

    def restore(self, fields: dict, scalars: dict) -> None:
        """Continue from :meth:`restart_data` of a run whose :meth:`store_state` built this one.

        The Simulation must have been constructed from that state (same particle order) with the
        same configuration, ``u_floor`` included (it is part of ``scalars``).
        """
        if float(scalars["u_floor"]) != self.integrator.u_floor:
            raise ValueError(f"restart data has u_floor {scalars['u_floor']!r} but this simulation uses "
                             f"{self.integrator.u_floor!r}: build its SimConfig with u_floor from the "
                             "restart data")
        fields = dict(fields)
        if "h_prev" not in fields and "h_next" in fields:
            fields["h_prev"] = np.zeros(self.n)  # written before the predictor kept a history
        for name in self._restart_field_names():
            if name not in fields:
                raise ValueError(f"restart data lacks the particle field {name!r}")
            self.store.put(name, fields[name])  # a ValueError unless it has the field's shape
        shape, rebuilds = scalars["grid"]["shape"], scalars["grid"]["rebuilds"]
        if scalars["initialised"]:
            # Rebuild the cell lists (for images before the first step) with the saved shape:
            # particles saved in the engine's order are already sorted by cell, so the stable
            # sort keeps them in place, which is also a check that fields and particles match.
            ids = self.store.arrays(("ids",))["ids"]
            self.grid.restore_schedule(shape, 1)
            self.grid.build()
            if not np.array_equal(ids, self.store.arrays(("ids",))["ids"]):
                raise ValueError("restart particles are not in the engine's cell order "
                                 "(build the Simulation from the saved store_state())")
        self.grid.restore_schedule(shape, rebuilds)
        stats = scalars["stats"]
        self.stats.steps = int(stats["steps"])
        self.stats.density_passes = int(stats["density_passes"])
        self.stats.density_sums = int(stats.get("density_sums", 0))
        self.stats.h_unconverged_steps = int(stats["h_unconverged_steps"])
        self.stats.min_dt = float(stats["min_dt"])
        self.stats.guards = {g: int(stats["guards"].get(g, 0)) for g in GUARD_NAMES}
        if self.config.uses_correction:
            self.stats.gradient_fallbacks = int(stats["guards"].get("gradient_fallback", 0))
            self.stats.guards["gradient_fallback"] = self.stats.gradient_fallbacks
        self.stats.guard_first = dict(stats["guard_first"])
        self.integrator.guard_count.from_numpy(np.array([self.stats.guards[g] for g in GUARD_NAMES],
                                                        dtype=np.int64))
        self._guard_total = sum(self.stats.guards[g] for g in GUARD_NAMES)
        self.time = float(scalars["time"])
        self._dt_next = float(scalars["dt_next"])
        self._dt_first = None if scalars["dt_first"] is None else float(scalars["dt_first"])
        self._dt_prev = float(scalars.get("dt_prev", 0.0))  # older snapshots: no history
        self._h_fail_run = int(scalars["h_fail_run"])
        t0 = scalars["initial_totals"]
        self.initial_totals = None if t0 is None else {
            k: (np.asarray(v, dtype=np.float64) if k == "momentum" else float(v)) for k, v in t0.items()}
        self._initialised = bool(scalars["initialised"])

    def derived(self) -> dict:
        """rho, P, divv, ngb, acc, udot and the formulation's own saved fields (q for the energy
        forms) in particle-id order."""
        names = ["rho", "P", "divv", "ngb", "ids", "acc", "udot"] + list(self._saved_fields())
        a = self.store.arrays(names)
        order = np.argsort(a.pop("ids"), kind="stable")
        return {k: v[order] for k, v in a.items()}

    def totals(self) -> dict:
        """Total mass, momentum (vector) and energy (kinetic + internal) of the synchronised state."""
        a = self.store.arrays(("m", "v", "u"))
        m = a["m"]
        v = a["v"].reshape(self.n, self.dim)
        kinetic = 0.5 * float(np.sum(m * np.sum(v * v, axis=1)))
        internal = float(np.sum(m * a["u"]))
        return {"mass": float(m.sum()), "momentum": (m[:, None] * v).sum(axis=0),
                "kinetic": kinetic, "internal": internal, "energy": kinetic + internal}

    def conservation(self) -> dict:
        """Relative drift of total momentum (|dP| / sum m|v|_0 scale) and total energy since the start."""
        if self.initial_totals is None:
            return {"momentum": 0.0, "energy": 0.0}
        now = self.totals()
        t0 = self.initial_totals
        a = self.store.arrays(("m",))
        scale = max(float(np.sum(a["m"])) * math.sqrt(max(2 * t0["energy"] / t0["mass"], 1e-300)), 1e-300)
        dp = float(np.linalg.norm(now["momentum"] - t0["momentum"])) / scale
        de = abs(now["energy"] - t0["energy"]) / abs(t0["energy"])
        return {"momentum": dp, "energy": de}

    def describe(self) -> dict:
        return asdict(self.config)

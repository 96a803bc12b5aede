"""Checkpoints (restart files): a running Simulation to a snapshot and back, bit for bit.

The snapshot format itself (SWIFT's HDF5 layout) is :mod:`tisph.io`; this module is the glue
that stores what a Simulation needs beyond its particles (the last force pass as datasets, the
engine's counters and configuration in ``/TisphRestart``) and restores it.
"""
from __future__ import annotations

import functools
import subprocess
from pathlib import Path
from typing import Any, Dict, Optional

from .io import PathLike, Snapshot, SnapshotError, _pad_columns, write_snapshot

RESTART_FORMAT = 1

# Simulation.restart_data() field -> snapshot dataset (SWIFT's names where SWIFT has one); a
# formulation's own fields add theirs (restart_datasets).
CORE_DATASETS = {"rho": "Densities", "P": "Pressures",
                 "acc": "Accelerations", "udot": "InternalEnergyRates", "divv": "VelocityDivergences",
                 "ngb": "NeighbourCounts", "alpha": "ViscosityParameters", "kappa": "PhaseWeights",
                 "h_next": "KernelSupportProposals", "h_prev": "PreviousKernelSupportProposals"}


def restart_datasets(formulation: str) -> Dict[str, str]:
    """Store field -> snapshot dataset of everything a restart of ``formulation`` reads back."""
    from .formulations import formulation_class

    out = dict(CORE_DATASETS)
    out.update({f.name: f.dataset for f in formulation_class(formulation).particle_fields if f.dataset})
    return out


@functools.lru_cache(maxsize=1)
def git_revision() -> Optional[str]:
    """``git describe --always --dirty`` of the tree tisph is imported from; None when unknown."""
    try:
        out = subprocess.run(["git", "-C", str(Path(__file__).resolve().parent), "describe", "--always",
                              "--dirty", "--abbrev=12"], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    text = out.stdout.strip()
    return text if out.returncode == 0 and text else None


def simulation_scheme(sim) -> Dict[str, Any]:
    """The HydroScheme entries of a :class:`tisph.simulation.Simulation` (scheme, kernel, gamma,
    eta, target neighbour number inside the support, dimension, CFL number)."""
    from .state import neighbour_number

    from .formulations import formulation_class

    cfg = sim.config
    return {"scheme": cfg.formulation, "description": formulation_class(cfg.formulation).description,
            "kernel": cfg.kernel, "gamma": cfg.gamma, "eta": cfg.eta,
            "neighbours": neighbour_number(cfg.eta, sim.dim), "dim": sim.dim, "cfl": cfg.cfl}


def write_simulation_snapshot(path: PathLike, sim, *, parameters: Dict[str, Any],
                              code: Optional[Dict[str, Any]] = None,
                              runner: Optional[Dict[str, Any]] = None) -> Path:
    """Snapshot of a running simulation, in the engine's current (cell) particle order.

    Besides the SWIFT fields it holds everything :func:`simulation_from_snapshot` needs to
    continue the run bit for bit: the previous force pass (Accelerations, InternalEnergyRates,
    VelocityDivergences) as datasets, and the engine's scalars (next dt, step and guard
    counters, grid schedule, resolved u floor, configuration) in ``/TisphRestart``.  ``runner``
    adds the caller's own state (JSON-able) as ``Snapshot.restart["runner"]``.
    """
    import dataclasses

    state = sim.store_state()
    fields, scalars = sim.restart_data()
    datasets = restart_datasets(sim.config.formulation)
    derived = {datasets[k]: (_pad_columns(v, 0.0) if k == "acc" else v) for k, v in fields.items()}
    config = dataclasses.asdict(sim.config)
    config["u_floor"] = scalars["u_floor"]
    restart = {"format": RESTART_FORMAT, "config": config, "engine": scalars, "runner": dict(runner or {})}
    code = dict(code or {})
    revision = git_revision()
    if revision and "Git Revision" not in code:
        code["Git Revision"] = revision
    return write_snapshot(path, state, derived=derived, scheme=simulation_scheme(sim), parameters=parameters,
                          code=code, restart=restart)


def simulation_from_snapshot(snapshot: Snapshot, config=None):
    """A :class:`tisph.simulation.Simulation` that continues the run stored in ``snapshot``.

    ``config`` (a SimConfig) defaults to the stored one; its ``u_floor`` is always taken from the
    snapshot.  Raises SnapshotError when the snapshot holds no restart data (e.g. one written by
    SWIFT, or by :func:`write_snapshot` alone).
    """
    import dataclasses

    from .simulation import SimConfig, Simulation

    restart = snapshot.restart
    if not restart or "engine" not in restart:
        raise SnapshotError(f"snapshot {snapshot.path}: holds no restart data (not written by a tisph run)")
    if restart.get("format") != RESTART_FORMAT:
        raise SnapshotError(f"snapshot {snapshot.path}: restart data format {restart.get('format')!r} "
                            f"is not {RESTART_FORMAT}")
    engine = restart["engine"]
    if config is None:
        known = {f.name for f in dataclasses.fields(SimConfig)}
        config = SimConfig(**{k: v for k, v in restart["config"].items() if k in known})
    config = dataclasses.replace(config, u_floor=float(engine["u_floor"]))
    state = snapshot.state.copy()
    state.extra = {}
    sim = Simulation(state, config)
    _restore(sim, snapshot, engine)
    return sim


def load_into_simulation(sim, snapshot: Snapshot) -> None:
    """Load a snapshot of the same run (same N, dimension and configuration) into an existing
    Simulation, as :func:`simulation_from_snapshot` would have built it, without compiling anew."""
    restart = snapshot.restart
    if not restart or "engine" not in restart:
        raise SnapshotError(f"snapshot {snapshot.path}: holds no restart data (not written by a tisph run)")
    if (snapshot.state.n, snapshot.dim) != (sim.n, sim.dim):
        raise SnapshotError(f"snapshot {snapshot.path}: {snapshot.state.n} particles in {snapshot.dim}D, "
                            f"the simulation has {sim.n} in {sim.dim}D")
    state = snapshot.state.copy()
    state.extra = {}
    sim.store.load(state)
    sim.time = float(state.time)
    _restore(sim, snapshot, restart["engine"])


def _restore(sim, snapshot: Snapshot, engine: Dict[str, Any]) -> None:
    fields = {}
    for name, dataset in restart_datasets(sim.config.formulation).items():
        if dataset in snapshot.derived:
            data = snapshot.derived[dataset]
            fields[name] = data[:, :snapshot.dim] if name == "acc" else data
    try:
        sim.restore(fields, engine)
    except (KeyError, TypeError, ValueError) as exc:
        raise SnapshotError(f"snapshot {snapshot.path}: restart data unusable ({exc})") from None

"""Restart from a snapshot: a run stopped and restarted ends bit for bit where the uninterrupted one does.

The gather design makes every sum's order a function of the particles' store order alone, so a
restart that restores that order, the previous force pass, the grid schedule and the runner's
stop times repeats the trajectory exactly (same thread count; np.array_equal, no tolerance).
"""
import json
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest

from tisph.apps._cli import main
from tisph.ics.square import square_initial_state
from tisph.numerics.simulation import SimConfig, Simulation
from tisph.numerics.state import ParticleState
from tisph.output import checkpoint, io
from tisph.scenes import sod
from tisph.scenes.restart import load_restart

# t_end 0.1 with outputs every 0.04 and snapshots every 0.03: the stop times interleave
# (0.03 s, 0.04 o, 0.06 s, 0.08 o, 0.09 s, 0.1 o), so the restarted run must cap dt at both.
SOD = ["--n", "60", "--t-end", "0.1", "--snapshot-dt", "0.03", "--set", "run.output_dt=0.04", "--quiet"]
STATE_FIELDS = ("x", "v", "u", "h", "m", "ids")


def run_sod(argv, capsys):
    code = main(sod.SCENE, argv)
    capsys.readouterr()
    return code


def snapshots(directory):
    return sorted((directory / "snapshots").glob("snapshot_*.hdf5"))


def assert_same_run(a: io.Snapshot, b: io.Snapshot) -> None:
    assert a.time == b.time
    for name in STATE_FIELDS:
        assert np.array_equal(getattr(a.state, name), getattr(b.state, name)), name
    assert sorted(a.derived) == sorted(b.derived)
    for name in a.derived:
        assert np.array_equal(a.derived[name], b.derived[name]), name
    assert a.restart["engine"] == b.restart["engine"]


@pytest.fixture(scope="module")
def sod_energy(tmp_path_factory):
    """An uninterrupted energy-form Sod run with snapshots, and one stopped after 23 steps."""
    base = tmp_path_factory.mktemp("sod_energy")
    full, stopped = base / "full", base / "stopped"
    assert main(sod.SCENE, SOD + ["--formulation", "energy", "--out", str(full)]) == 0
    assert main(sod.SCENE, SOD + ["--formulation", "energy", "--max-steps", "23", "--out", str(stopped)]) == 0
    return full, stopped


def test_snapshots_are_written_every_snapshot_dt_and_at_the_end(sod_energy):
    full, stopped = sod_energy
    times = [io.load(p).time for p in snapshots(full)]
    assert [p.name for p in snapshots(full)] == [f"snapshot_{k:04d}.hdf5" for k in range(5)]
    assert times == [0.0, 0.03, 0.06, 0.09, 0.1]
    summary = json.loads((full / "summary.json").read_text())
    assert summary["runs"]["energy"]["snapshots"] == [str(p) for p in snapshots(full)]
    last = io.load(snapshots(stopped)[-1])
    assert last.restart["engine"]["stats"]["steps"] == 23
    assert 0.03 < last.time < 0.06  # stopped between two stop times


def test_sod_energy_restart_after_max_steps_is_bitwise(sod_energy, tmp_path, capsys):
    full, stopped = sod_energy
    resumed = tmp_path / "resumed"
    # the stored run.max_steps = 23 would stop at once: override it on the command line
    code = run_sod(["--restart", str(snapshots(stopped)[-1]), "--max-steps", "0", "--out", str(resumed)],
                   capsys)
    assert code == 0
    assert_same_run(io.load(snapshots(full)[-1]), io.load(snapshots(resumed)[-1]))
    a = json.loads((full / "summary.json").read_text())
    b = json.loads((resumed / "summary.json").read_text())
    assert b["restarted_from"] == str(snapshots(stopped)[-1])
    assert (b["steps"], b["t_end"], b["errors"], b["conservation"]) == (a["steps"], a["t_end"], a["errors"],
                                                                         a["conservation"])
    # numbering continues after the snapshot restarted from (index 2): 3 (t = 0.06), 4, 5 (end)
    assert [p.name for p in snapshots(resumed)] == ["snapshot_0003.hdf5", "snapshot_0004.hdf5",
                                                    "snapshot_0005.hdf5"]


def test_sod_standard_restart_from_a_periodic_snapshot_is_bitwise(tmp_path, capsys):
    full, resumed = tmp_path / "full", tmp_path / "resumed"
    assert run_sod(SOD + ["--formulation", "standard", "--out", str(full)], capsys) == 0
    start = snapshots(full)[1]  # t = 0.03
    assert run_sod(["--restart", str(start), "--out", str(resumed)], capsys) == 0
    a, b = io.load(snapshots(full)[-1]), io.load(snapshots(resumed)[-1])
    assert a.scheme["scheme"] == "standard" and b.time == 0.1
    assert_same_run(a, b)


def moving_square(n: int = 16, seed: int = 3):
    """The square test advected diagonally, with a seeded velocity perturbation (particles
    change cells and order every few steps)."""
    state = square_initial_state(n, velocity=(1.0, 0.5))
    state.v += 0.05 * np.random.default_rng(seed).normal(size=state.v.shape)
    state.extra = {}
    return state


def shuffled(state: ParticleState, seed: int) -> ParticleState:
    """The same particles in a seeded random order (the first cell sort then reorders them)."""
    order = np.random.default_rng(seed).permutation(state.n)
    return ParticleState(state.x[order], state.v[order], state.m[order], state.u[order], state.h[order],
                         state.box, ids=state.ids[order])


def assert_restart_continues_bitwise(a: Simulation, tmp_path, steps: int, fields: tuple = ()) -> tuple:
    """Snapshot ``a``, step it ``steps`` more, restore a second run from the snapshot and step it
    as far: the state and the store ``fields`` must agree bit for bit.  Closes ``a`` (the restored
    run reuses its engine); returns (the snapshot, ``a``'s final ``fields``)."""
    snapshot = io.load(checkpoint.write_simulation_snapshot(tmp_path / "snapshot_0001.hdf5", a,
                                                            parameters={"Scene:name": "square"}))
    for _ in range(steps):
        a.step()
    sa, fields_a = a.store_state(), a.store.arrays(fields)
    a.close()
    b = checkpoint.simulation_from_snapshot(snapshot)
    for _ in range(steps):
        b.step()
    sb, fields_b = b.store_state(), b.store.arrays(fields)
    for name in STATE_FIELDS:
        assert np.array_equal(getattr(sa, name), getattr(sb, name)), name
    for name in fields:
        assert np.array_equal(fields_a[name], fields_b[name]), name
    b.close()
    return snapshot, fields_a


def test_2d_energy_form_restart_is_bitwise_and_a_naive_one_is_not(tmp_path):
    """40 steps straight vs 19 + snapshot + restore + 21: identical.  The grid re-chooses its
    cells every 16 builds, so the restored run crosses a resize (builds 32 and 48).

    Rebuilding from the synchronised (x, v, u, h) alone and calling initialise() is not
    enough: the opening kick of the next step uses the previous force pass, computed from
    the predicted vp, up, which differs in the last bits and then grows."""
    config = SimConfig(formulation="energy", kernel="wendland_c2", balsara=True, alpha=1.0)
    a = Simulation(moving_square(), config)
    for _ in range(19):
        a.step()
    path = checkpoint.write_simulation_snapshot(tmp_path / "snapshot_0001.hdf5", a,
                                                parameters={"Scene:name": "square"})
    snapshot = io.load(path)
    for _ in range(21):
        a.step()
    # each run's engine is given back before the next starts, so all three share one engine
    sa, time_a, dt_a, q_a, x_a = (a.store_state(), a.time, a.timestep(), a.derived()["q"].tobytes(),
                                  a.state().x)
    a.close()
    b = checkpoint.simulation_from_snapshot(snapshot)
    assert b.grid.rebuilds == 20 and b.stats.steps == 19
    for _ in range(21):
        b.step()
    sb = b.store_state()
    for name in STATE_FIELDS:
        assert np.array_equal(getattr(sa, name), getattr(sb, name)), name
    assert time_a == b.time and dt_a == b.timestep()
    assert q_a == b.derived()["q"].tobytes()
    b.close()

    naive = Simulation(snapshot.state, config)  # same order and state, fresh force pass
    for _ in range(21):
        naive.step()
    sn = naive.state()
    dx = np.max(np.abs(sn.x - x_a))
    assert 1e-9 < dx < 1e-4  # measured 2.8e-6


@pytest.mark.parametrize("scene, argv", [
    ("square", ["--n", "16", "--t-end", "0.1"]),
    ("kh", ["--n", "16", "--t-end", "0.1", "--set", "sph.force_pass=symmetric"]),
])
def test_one_thread_and_two_threads_agree_bit_for_bit(tmp_path, scene, argv):
    """Every loop compiles the same on any number of threads (tisph.backend.serial_loops: the pair
    loops always parallel), every pair sum has one order (the gathers' per particle, the symmetric
    force pass's by colour, tisph.numerics.colouring) and every reduction is exact (min, max,
    integer counts): a one-thread and a two-thread run end bit for bit the same."""
    finals, steps = [], []
    for threads in (1, 2):
        out = tmp_path / f"threads{threads}"
        cmd = [sys.executable, "-m", f"tisph.apps.{scene}", *argv,
               "--threads", str(threads), "--no-frames", "--quiet", "--out", str(out)]
        done = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ), timeout=300)
        assert done.returncode == 0, done.stderr
        finals.append(io.load(snapshots(out)[-1]))
        steps.append(json.loads((out / "summary.json").read_text())["steps"])
    assert steps[0] == steps[1] > 10
    one, two = finals
    assert one.time == two.time
    for name in ("ids", "x", "v", "u", "h"):
        assert np.array_equal(getattr(one.state, name), getattr(two.state, name)), name


def test_a_tisph_01_snapshot_restarts_under_the_new_formulation_names(sod_energy, tmp_path):
    """tisph 0.1 called the seed's symmetrised equations "energy": its snapshots name that."""
    old = tmp_path / "old.hdf5"
    shutil.copy(snapshots(sod_energy[1])[-1], old)
    params = sod.SCENE.parameters()
    snapshot = load_restart(sod.SCENE, params, str(old))
    assert params["sph.formulation"] == "energy" == snapshot.restart["config"]["formulation"]
    with h5py.File(old, "r+") as fh:
        fh["Code"].attrs["Code Version"] = "0.1.0"
    params = sod.SCENE.parameters()
    snapshot = load_restart(sod.SCENE, params, str(old))
    assert params["sph.formulation"] == "energy-seed" == snapshot.restart["config"]["formulation"]

"""The symmetric passes (tisph.numerics.symmetric_force and symmetric_slopes, sph.force_pass =
symmetric): the block colouring never lets two blocks of a colour write to one particle, every
formulation's forces and the reconstruction's slopes equal the gather's to rounding, and whole runs
agree with the gather's to the summation order's rounding."""
import itertools

import numpy as np
import pytest

import tisph
from tisph.numerics.colouring import axis_blocks


def write_sets_meet(lo_a, hi_a, lo_b, hi_b, reach, n):
    """Whether the blocks [lo, hi) of one axis of n periodic cells, each widened by ``reach``
    cells, share a cell."""
    a = {(c % n) for c in range(lo_a - reach, hi_a + reach)}
    b = {(c % n) for c in range(lo_b - reach, hi_b + reach)}
    return bool(a & b)


@pytest.mark.parametrize("n, reach", [(24, 2), (47, 2), (9, 2), (5, 3), (13, 1), (4, 2), (100, 7)])
def test_blocks_of_one_colour_never_write_to_the_same_cell(n, reach):
    """Brute force over every pair of blocks of an axis: the same colour means write sets apart
    (across the periodic boundary too); every cell in exactly one block, blocks at least 2 reach
    wide unless the axis is a single block."""
    lo, hi, colour = axis_blocks(n, reach)
    assert lo[0] == 0 and hi[-1] == n and np.all(lo[1:] == hi[:-1])
    assert len(lo) == 1 or np.all(hi - lo >= 2 * reach)
    for a, b in itertools.combinations(range(len(lo)), 2):
        if colour[a] == colour[b]:
            assert not write_sets_meet(lo[a], hi[a], lo[b], hi[b], reach, n), (a, b, colour)
    assert set(colour) <= {0, 1, 2} and (len(lo) % 2 == 0 or len(lo) == 1 or colour[-1] == 2)


def forces(scene, force_pass, **kwargs):
    """acc, du/dt and the signal velocity (by particle id) after 3 steps, and the run (the steps
    give the square's particles at rest relative to each other some motion, so du/dt != 0)."""
    sets = dict(kwargs.pop("set", {}), **{"sph.force_pass": force_pass})
    run = tisph.scene(scene, set=sets, **kwargs)
    sim = run.ctx.runs[0].sim
    for _ in range(3):
        sim.step()
    a = sim.store.arrays(("ids", "acc", "udot", "vsig"))
    order = np.argsort(a["ids"])
    return {k: a[k][order] for k in ("acc", "udot", "vsig")}, run


@pytest.mark.parametrize("scene, kwargs", [
    ("kh", dict(n=16)),  # energy, linear gradients, reconstruction, viscosity switch, Balsara
    ("kh", dict(n=16, formulation="standard", set={"sph.conductivity": 0.5})),
    ("square", dict(n=16, formulation="standard-gradh")),  # (energy-seed shares its generic pair terms)
    ("blob", dict(n=8, set={"blob.dim": 3, "blob.radius": 0.2})),
])
def test_the_symmetric_pass_gives_the_gathers_forces_to_rounding(scene, kwargs):
    """Each pair's terms are the gather's (from j's side with the separation negated); only the
    order of each particle's sum differs, and the 3 steps before carry that rounding into the state:
    acc and du/dt to 1e-11 of their largest value, the signal velocity (a maximum) to 1e-13
    (measured at most 4e-14 and 5e-16)."""
    gathered, run = forces(scene, "gather", **dict(kwargs))
    run.close()
    symmetric, run = forces(scene, "symmetric", **dict(kwargs))
    run.close()
    for name, tol in (("acc", 1e-11), ("udot", 1e-11), ("vsig", 1e-13)):
        g, s = gathered[name], symmetric[name]
        scale = float(np.max(np.abs(g)))
        assert scale > 0.0 and np.max(np.abs(g - s)) <= tol * scale, (name, np.max(np.abs(g - s)), scale)


def test_the_symmetric_slopes_are_the_gathers_to_rounding():
    """With sph.reconstruct = linear the matrices C_i, the slopes of v and u and the shock indicator
    come from the symmetric pass too (tisph.numerics.symmetric_slopes): to 1e-12 of their largest
    value after 3 steps of the KH scene (measured 3e-15 for C, grad v, grad u and 4e-13 for the
    indicator, a quotient of small numbers)."""
    values = []
    for force_pass in ("gather", "symmetric"):
        run = tisph.scene("kh", n=16, set={"sph.force_pass": force_pass})
        sim = run.ctx.runs[0].sim
        for _ in range(3):
            sim.step()
        a = sim.store.arrays(("ids", "corr", "gradv", "gradu", "shock"))
        order = np.argsort(a["ids"])
        values.append({k: a[k][order] for k in ("corr", "gradv", "gradu", "shock")})
        run.close()
    for name, g in values[0].items():
        s, scale = values[1][name], float(np.max(np.abs(g)))
        assert scale > 0.0 and np.max(np.abs(g - s)) <= 1e-12 * scale, (name, np.max(np.abs(g - s)), scale)


@pytest.mark.parametrize("scene, kwargs, key", [
    ("sod", dict(n=200), "L1_rho"),
    ("contact", dict(n=100, t_end=0.2), "max_dP"),
    ("square", dict(n=16, t_end=0.2), "rho_l1"),
])
def test_runs_agree_with_the_gather_to_the_summation_order(scene, kwargs, key):
    """The same steps and the errors to 1e-9 relative (measured 1e-13 to 1e-14)."""
    results = []
    for force_pass in ("gather", "symmetric"):
        run = tisph.scene(scene, set={"sph.force_pass": force_pass}, **kwargs)
        run.advance(run.params["run.t_end"])
        errors = run.errors()
        results.append((run.ctx.runs[0].sim.stats.steps, errors.get("energy", errors)[key]))
        run.close()
    (steps_g, error_g), (steps_s, error_s) = results
    assert steps_g == steps_s > 10
    assert error_s == pytest.approx(error_g, rel=1e-9) and error_g > 0.0


def test_a_symmetric_run_restarts_bit_for_bit(stop_and_resume):
    """The colouring follows the grid a restart rebuilds: a run stopped and resumed from its
    snapshot ends where the uninterrupted one does, bit for bit."""
    from tisph.scenes import kh

    argv = ["--n", "16", "--t-end", "0.06", "--set", "sph.force_pass=symmetric", "--no-frames", "--quiet",
            "--snapshot-dt", "0.03"]
    a, b = stop_and_resume(kh.SCENE, argv, 15, resume=["--no-frames"])
    assert a.time == b.time == pytest.approx(0.06)
    for name in ("x", "v", "u", "h"):
        assert np.array_equal(getattr(a.state, name), getattr(b.state, name)), name


def test_auto_takes_the_symmetric_passes_from_16384_particles():
    from tisph.numerics.config import SimConfig
    from tisph.numerics.engine import SYMMETRIC_FROM, EngineKey

    assert SimConfig().force_pass == "auto" and SYMMETRIC_FROM == 16384
    assert EngineKey.of(SimConfig(), 2, SYMMETRIC_FROM - 1).force_pass == "gather"
    assert EngineKey.of(SimConfig(), 2, SYMMETRIC_FROM).force_pass == "symmetric"
    assert EngineKey.of(SimConfig(force_pass="symmetric"), 2, 100).force_pass == "symmetric"
    assert EngineKey.of(SimConfig(force_pass="gather"), 3, 10 ** 6).force_pass == "gather"


"""The blob scene (tisph.scenes.blob): initial state through the engine, the diagnostic, the CLI."""
from __future__ import annotations

import csv
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

from tisph.apps._cli import main, parse
from tisph.apps._errors import EXIT_BAD_INPUT
from tisph.ics.blob import PHASE_CLOUD, ball_volume, blob_initial_state
from tisph.numerics.simulation import Simulation
from tisph.output.video import read_video_info
from tisph.scenes import blob
from tisph.scenes.runs import sim_config

GAMMA = 5.0 / 3.0
TAU_KH = 1.6 * 2 * 0.1 * math.sqrt(10.0) / (2.7 * math.sqrt(GAMMA))  # Agertz et al. 2007
N_2D = 32  # tiny: 1,614 particles, 332 in the cloud (10 per cloud radius)


def scene_params(**overrides):
    params = blob.SCENE.parameters()
    for key, value in overrides.items():
        params.set(key, value)
    return params


# -- parameters and initial state --------------------------------------------------------------

def test_defaults_and_times_in_tau_kh():
    params, _ = parse(blob.SCENE, [])
    assert params["blob.dim"] == 2 and params["run.n"] == 48
    assert (params["sph.kernel"], params["sph.eta"], params["sph.balsara"]) == ("wendland_c4", 1.74, True)
    assert params["run.t_end"] == pytest.approx(4.0 * TAU_KH, rel=1e-14)
    assert params["run.output_dt"] == pytest.approx(0.05 * TAU_KH, rel=1e-14)
    assert blob.setup(params)["v_wind"] == pytest.approx(2.7 * math.sqrt(GAMMA), rel=1e-15)  # wind's c
    params3, _ = parse(blob.SCENE, ["--set", "blob.dim=3"])
    assert params3["run.n"] == 20 and params3["run.resolution"] == 256 and blob.SCENE.dim(params3) == 3
    assert params["run.resolution"] == 512 and params["sph.cell_fraction"] == 1.0
    assert params3["sph.cell_fraction"] == 0.5
    # tau_KH scales as 1 / v_wind; explicit --n and --t-end win
    fast, _ = parse(blob.SCENE, ["--set", "blob.mach=5.4", "--n", "30"])
    assert fast["run.t_end"] == pytest.approx(2.0 * TAU_KH, rel=1e-14) and fast["run.n"] == 30
    fixed, _ = parse(blob.SCENE, ["--t-end", "0.5", "--set", "blob.t_end_tau=2"])
    assert fixed["run.t_end"] == 0.5


def test_separate_phases_removes_only_close_wind_particles():
    raw = blob_initial_state(N_2D, dim=2, eta=1.74)
    state = blob.separate_phases(raw, 0.5, 1.0)
    phase, raw_phase = state.extra["phase"], raw.extra["phase"]
    spacing = 1.0 / N_2D
    np.testing.assert_array_equal(state.x[phase == PHASE_CLOUD], raw.x[raw_phase == PHASE_CLOUD])
    removed = int(np.sum(raw_phase != PHASE_CLOUD) - np.sum(phase != PHASE_CLOUD))
    assert 0 < removed < 2 * math.pi * 0.1 / spacing  # fewer than one per wind spacing of the rim
    gaps = np.linalg.norm(state.x[phase != PHASE_CLOUD, None] - state.x[None, phase == PHASE_CLOUD], axis=2)
    assert gaps.min() >= 0.5 * spacing
    raw_gaps = np.linalg.norm(raw.x[raw_phase != PHASE_CLOUD, None] - raw.x[None, raw_phase == PHASE_CLOUD],
                              axis=2)
    assert np.sum(raw_gaps.min(axis=1) < 0.5 * spacing) == removed  # brute force agrees
    assert blob.separate_phases(raw, 0.0, 1.0) is raw


@pytest.fixture(scope="module")
def initial():
    """Both formulations at t = 0 (n = 32, 2D), then three steps; grids count candidates."""
    params = scene_params(**{"run.n": N_2D})
    state = blob.build(params)
    out = {"params": params, "state": state, "setup": blob.setup(params)}
    for form in ("standard", "energy-seed"):
        sim = Simulation(state.copy(), sim_config(blob.SCENE, params, form), track_candidates=True)
        sim.initialise()
        derived, now = sim.derived(), sim.state()
        mass0 = blob.cloud_mass(sim, params)
        sim.grid.reset_candidates()
        for _ in range(3):
            sim.step()
        out[form] = {"rho": derived["rho"], "P": derived["P"], "x": now.x, "cloud_mass": mass0,
                     "conservation": sim.conservation(), "steps": sim.stats.steps,
                     "candidates": sim.grid.candidate_ratio()}
        sim.close()  # its engine serves the next run of its key (the uniform box's below)
    config = sim_config(blob.SCENE, params, "energy-seed")
    out["uniform"] = blob.measure_candidate_ratio(blob.uniform_state(params), config, steps=3)
    return out


def _radius(x, p):
    return np.linalg.norm(x - p["centre"], axis=1) / p["radius"]


def test_initial_contrast_and_cloud_mass_through_sph_density(initial):
    p, state = initial["setup"], initial["state"]
    cloud = state.extra["phase"] == PHASE_CLOUD
    lattice_mass = state.m[cloud].sum()
    # the carved lattice holds rho_cloud pi R^2 up to its jagged rim (measured +2.0% at n = 32)
    assert abs(lattice_mass / (10.0 * ball_volume(0.1, 2)) - 1.0) < 0.5 * 2 * (state.m[0] / 10.0) ** 0.5 / 0.1
    for form in ("standard", "energy-seed"):
        r = _radius(initial[form]["x"], p)
        rho = initial[form]["rho"]
        assert np.mean(rho[r < 0.3]) == pytest.approx(10.0, rel=1e-2)  # measured 10.01
        assert np.all(np.abs(rho[r > 3.0] - 1.0) < 2e-3)  # measured 1.001
    # the seed's energy form: rho = q / u, every cloud particle passes the cuts; standard SPH smooths the rim
    assert initial["energy-seed"]["cloud_mass"] == pytest.approx(lattice_mass, rel=1e-12)
    assert 0.9 < initial["standard"]["cloud_mass"] / lattice_mass < 1.0  # measured 0.940


def test_initial_pressure_equilibrium(initial):
    """Uniform P = 1 away from the rim in both; at the rim the seed's energy form stays within
    35 % (measured 0.33) and standard SPH shows its pressure blip on the wind side (measured 1.08)."""
    p = initial["setup"]
    for form, rim_limit in (("energy-seed", 0.35), ("standard", None)):
        P = initial[form]["P"]
        r = _radius(initial[form]["x"], p)
        away = (r < 0.3) | (r > 2.5)
        assert np.max(np.abs(P[away] - 1.0)) < 5e-3  # measured 1.6e-3 (energy), 2.7e-3 (standard)
        if rim_limit is not None:
            assert np.max(np.abs(P - 1.0)) < rim_limit
    assert np.max(initial["standard"]["P"]) > 1.5


def test_short_2d_runs_conserve_momentum(initial):
    for form in ("standard", "energy-seed"):
        assert initial[form]["steps"] == 3
        assert initial[form]["conservation"]["momentum"] < 1e-13  # pairwise forces: round-off
        assert initial[form]["conservation"]["energy"] < 1e-4


def test_candidate_ratio_within_small_factor_of_uniform(initial):
    """Per-cell reach radii keep the candidates per interacting pair near the uniform box's
    (measured 4.2 against 2.8 at n = 32 over three steps)."""
    uniform = initial["uniform"]["ratio"]
    assert 2.0 < uniform < 3.5
    for form in ("standard", "energy-seed"):
        assert initial[form]["candidates"] / uniform < 1.8


# -- the diagnostic on synthetic data ----------------------------------------------------------

def test_cloud_mass_of_synthetic_particles():
    """rho_cloud 10, u_wind 1.5 (the defaults): counted when rho > 6.4 and u < 1.35, strictly."""
    params = scene_params()
    rho = np.array([10.0, 6.4, 6.41, 20.0, 10.0, 0.6])
    u = np.array([0.15, 0.15, 1.3499, 1.35, 1.0, 0.1])
    m = np.array([1.0, 2.0, 4.0, 8.0, 16.0, 32.0])
    fake = SimpleNamespace(state=lambda: SimpleNamespace(u=u, m=m), derived=lambda: {"rho": rho})
    assert blob.cloud_mass(fake, params) == pytest.approx(1.0 + 4.0 + 16.0, rel=1e-15)
    params.set("blob.rho_threshold", 0.05)  # rho > 0.5: only the hot particle (8) stays out
    assert blob.cloud_mass(fake, params) == pytest.approx(1.0 + 2.0 + 4.0 + 16.0 + 32.0, rel=1e-15)


def test_fraction_series_figures_and_csv():
    tau = 0.5
    run = SimpleNamespace(formulation="energy",
                          series={"cloud_mass": [(0.0, 4.0), (0.5, 3.2), (1.0, 1.6), (1.5, 0.4)]})
    times, fractions = blob.fraction_series(run)
    np.testing.assert_allclose(fractions, [1.0, 0.8, 0.4, 0.1], rtol=1e-15)
    assert blob.fraction_at(times, fractions, 0.75) == pytest.approx(0.6, rel=1e-14)
    assert blob.fraction_at(times, fractions, 1.6) is None
    errors = blob.fraction_errors(times, fractions, tau, scene_params())
    assert errors == pytest.approx({"fraction_t1tau": 0.8, "fraction_t2tau": 0.4, "fraction_t3tau": 0.1,
                                    "t_half_tau": 1.75}, rel=1e-14)  # 1 + (0.8 - 0.5) / 0.4
    short = blob.fraction_errors(times[:2], fractions[:2], tau, scene_params())
    assert short == {"fraction_t1tau": pytest.approx(0.8, rel=1e-15)}
    empty = SimpleNamespace(formulation="standard", series={"cloud_mass": [(0.0, 0.0), (0.5, 0.0)]})
    assert np.all(np.isnan(blob.fraction_series(empty)[1]))


# -- the command line ----------------------------------------------------------------------------

def _read_csv(path):
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    return rows[0], np.array(rows[1:], dtype=float)


def test_cli_2d_compare_end_to_end(tmp_path, capsys):
    out = tmp_path / "blob2d"
    argv = ["--n", "24", "--compare", "--out", str(out), "--set", "blob.t_end_tau=0.04",
            "--set", "blob.output_dt_tau=0.02", "--set", "run.resolution=64", "--quiet"]
    assert main(blob.SCENE, argv) == 0
    capsys.readouterr()
    header, table = _read_csv(out / "cloud_fraction.csv")
    assert header == ["t", "t_over_tau_kh", "standard", "energy"]
    np.testing.assert_allclose(table[:, 1], [0.0, 0.02, 0.04], atol=1e-9)
    np.testing.assert_allclose(table[:, 0], table[:, 1] * TAU_KH, rtol=1e-9, atol=1e-12)
    assert np.all(table[0, 2:] == 1.0) and np.all(np.abs(table[:, 2:] - 1.0) < 0.1)
    frames = sorted((out / "frames").glob("frame_*.png"))
    assert len(frames) == 3
    with Image.open(frames[0]) as first:
        width, height = first.size
    assert height == 2 * 32 + 4 and width > 64 and width % 2 == 0  # two 64 x 32 panels stacked
    assert read_video_info(out / "blob.mp4") == (3, width, height)
    with Image.open(out / "cloud_fraction.png") as plot:
        assert plot.size[0] > 300
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["formulation"] == "standard,energy" and summary["dim"] == 2
    assert summary["blob"]["tau_KH"] == pytest.approx(TAU_KH, rel=1e-14)
    for column, form in ((2, "standard"), (3, "energy")):
        assert summary["conservation"][form]["momentum"] < 1e-13  # round-off (measured 1e-15 - 1e-14)
        np.testing.assert_allclose(summary["cloud_fraction"][form], table[:, column], rtol=1e-9)
        assert summary["cloud_fraction_at"][form] == {"1": None, "2": None, "3": None}  # not reached
    assert summary["errors"] == {}


def test_cli_3d_compare_slice_and_projection(tmp_path, capsys):
    out = tmp_path / "blob3d"
    argv = ["--n", "12", "--compare", "--out", str(out), "--set", "blob.dim=3",
            "--set", "blob.t_end_tau=0.02", "--set", "blob.output_dt_tau=0.02", "--set", "run.resolution=32",
            "--quiet"]
    assert main(blob.SCENE, argv) == 0
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["dim"] == 3 and summary["n_particles"] > 1500
    for form in ("standard", "energy"):
        assert summary["runs"][form]["steps"] >= 2
        assert summary["conservation"][form]["momentum"] < 1e-13  # round-off (measured 1e-15 - 1e-14)
        assert summary["cloud_fraction"][form][0] == 1.0
    frames = sorted((out / "frames").glob("frame_*.png"))
    with Image.open(frames[-1]) as last:
        width, height = last.size
    assert len(frames) == 2 and height == 2 * 16 + 4 and width > 2 * 32  # (slice | column) per row
    assert read_video_info(out / "blob.mp4") == (2, width, height)


def test_bad_blob_inputs_give_one_line_errors(tmp_path, capsys):
    cases = [(["--set", "blob.dim=4"], "blob.dim must be <= 3, got 4"),
             (["--set", "blob.dim=1"], "blob.dim must be >= 2, got 1"),
             (["--set", "blob.t_end_tau=0"], "blob.t_end_tau must be > 0, got 0.0"),
             (["--set", "blob.dim=3", "--set", "blob.lattice=hexagonal"],
              "blob.lattice=hexagonal is 2-dimensional"),
             (["--set", "blob.vmin=40"], "need 0 < blob.vmin < blob.vmax"),
             (["--set", "blob.upstream=0.5"], "the cloud must lie inside the box along the wind"),
             (["--set", "blob.report_times=1,later"], "blob.report_times must be comma-separated numbers")]
    for argv, message in cases:
        code = main(blob.SCENE, argv + ["--out", str(tmp_path / "never")])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == EXIT_BAD_INPUT and len(err) == 1 and message in err[0]
    assert not (tmp_path / "never").exists()

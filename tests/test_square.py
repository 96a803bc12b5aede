"""The square test scene (Saitoh & Makino 2013): errors against the initial state."""
import json
import math

import pytest

from tisph.apps import _cli
from tisph.numerics.simulation import Simulation
from tisph.scenes import square
from tisph.scenes.runs import sim_config


class _Run:
    def __init__(self, sim):
        self.sim = sim


def square_errors(formulation, n=16, t_end=0.5):
    params = square.SCENE.parameters()
    params.set("run.n", n)
    square.SCENE.validate(params)
    sim = Simulation(square.build(params), sim_config(square.SCENE, params, formulation))
    sim.initialise()
    start = square.evaluate(_Run(sim), params)
    while sim.time < t_end - 1e-12:
        sim.step(min(sim.timestep(), t_end - sim.time))
    return start, square.evaluate(_Run(sim), params), sim


def test_square_cli_writes_its_errors_and_picture(tmp_path, capsys):
    # before the module's runs below, which hold their engines while the file runs: the energy form's
    # serves them after this run
    code = _cli.main(square.SCENE, ["--n", "8", "--t-end", "0.01", "--quiet",
                                    "--formulation", "energy", "--out", str(tmp_path),
                                    "--set", "run.snapshots=false"])
    assert code == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["n_particles"] == 8 * 8 - 4 * 4 + 8 * 8
    assert set(summary["errors"]) == {"rho_l1", "v_rms"}
    assert math.isfinite(summary["errors"]["rho_l1"])
    assert (tmp_path / "square.png").stat().st_size > 1000


@pytest.fixture(scope="module")
def runs():
    return {f: square_errors(f) for f in ("standard", "energy")}


def test_initial_state_is_at_rest_and_its_density_error_is_the_smoothed_edge(runs):
    """t = 0: v = 0 exactly; rho_l1 is the kernel smoothing of the step at the square's edge
    (about a quarter of the particles lie within one support of it at n = 16)."""
    for start, _, _ in runs.values():
        assert start["v_rms"] == 0.0
        assert 0.05 < start["rho_l1"] < 0.2


def test_the_energy_form_keeps_the_square_better_than_standard_sph(runs):
    """n = 16, t = 0.5 (measured: rho_l1 0.32 standard, 0.18 energy; v_rms 0.033, 0.015)."""
    _, standard, sim_s = runs["standard"]
    _, gradh, sim_g = runs["energy"]
    assert gradh["rho_l1"] < 0.7 * standard["rho_l1"]
    assert gradh["v_rms"] < 0.7 * standard["v_rms"]
    assert standard["v_rms"] < 0.06
    for sim in (sim_s, sim_g):
        assert sim.conservation()["momentum"] < 1e-13
        assert sim.conservation()["energy"] < 1e-4


@pytest.mark.parametrize("argv,message", [
    (["--n", "10"], "--n must be a multiple of 4 for the square test, got 10"),
    (["--set", "square.density_ratio=2"], "equal masses need n sqrt(square.density_ratio) / 2 to be whole"),
])
def test_bad_square_input_is_a_one_line_error(tmp_path, capsys, argv, message):
    code = _cli.main(square.SCENE, argv + ["--out", str(tmp_path / "x")])
    assert code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()

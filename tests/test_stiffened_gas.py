"""The stiffened gas (tisph.numerics.eos.StiffenedGas) and the water-air tube (tisph.scenes.water_air):
the equation of state in numpy, its parameters, each formulation's pressure and sound speed from it,
the tube against the exact solution, the lagged weight's failure and its restart, bad input."""
import json
import math

import numpy as np
import pytest

import tisph
from tisph.analysis.riemann import RiemannMaterial, RiemannState, solve_star
from tisph.apps._cli import main
from tisph.numerics import eos
from tisph.params import Parameters
from tisph.scenes import water_air

WATER, AIR = eos.StiffenedGas(4.4, 6.0e8), eos.IdealGas(1.4)


def test_the_stiffened_gas_in_numpy():
    rho, P = np.array([1000.0, 805.0]), np.array([1.0e9, 1.4e7])
    u = WATER.internal_energy(rho, P)
    np.testing.assert_allclose(u, (P + 4.4 * 6e8) / (3.4 * rho), rtol=1e-15)
    np.testing.assert_allclose(WATER.pressure(rho, u), P, rtol=1e-12)
    np.testing.assert_allclose(WATER.sound_speed(rho, u), np.sqrt(4.4 * (P + 6e8) / rho), rtol=1e-12)
    assert WATER.sound_speed(1000.0, WATER.internal_energy(1000.0, 1e9)) == pytest.approx(2653.3, abs=0.1)
    # p_inf = 0 is the ideal gas
    no_stiffness = eos.StiffenedGas(1.4, 0.0)
    np.testing.assert_allclose(no_stiffness.pressure(rho, u), AIR.pressure(rho, u), rtol=1e-15)
    assert eos.as_material(WATER.record()) == WATER
    assert eos.stiff((AIR, WATER)) and not eos.stiff((AIR, no_stiffness))
    with pytest.raises(ValueError, match="gamma > 1, got 1.0"):
        eos.StiffenedGas(1.0, 6e8)
    with pytest.raises(ValueError, match="p_inf >= 0, got -1.0"):
        eos.StiffenedGas(4.4, -1.0)


def test_a_stiffened_gas_declares_its_p_inf_and_the_table_follows_the_parameters():
    declared = eos.material_parameters((WATER, AIR))
    assert list(declared) == ["eos.p_inf", "eos1.gamma"] and declared["eos.p_inf"].default == 6e8
    table = eos.material_table(Parameters({"eos.gamma": 4.4, "eos.p_inf": 3e8, "eos1.gamma": 1.4}), 2)
    assert table == (eos.StiffenedGas(4.4, 3e8), AIR)
    row = eos.table_array(table)[0]
    assert row[eos.TABLE_COLUMNS.index("gamma_p_inf")] == 4.4 * 3e8
    assert row[eos.TABLE_COLUMNS.index("p_inf")] == 3e8


@pytest.fixture(scope="module")
def tube():
    """Both formulations of the water-air tube at n = 100 (t = 2.4e-4 s): fields and errors."""
    run = tisph.scene("water_air", n=100, compare=True)
    run.advance(run.params["run.t_end"])
    out = {"errors": run.errors(), "params": run.params}
    for r in run.ctx.runs:
        store = r.sim.store.arrays(("up", "rho", "P", "cs", "material"))
        out[r.formulation] = (store, r.sim.conservation(), r.sim.stats.guards)
    run.close()
    return out


@pytest.mark.parametrize("formulation", ["standard", "energy"])
def test_each_formulation_takes_its_pressure_and_sound_speed_from_each_particles_material(tube, formulation):
    """P_i and c_i of the last density pass from rho_i and u_i by each particle's own material; the
    store's u is the kicked one (up to 1.3e-5 of u from the u the pass used, in the shocked air), hence
    1e-4 of P + gamma p_inf: a wrong gamma or a missing p_inf is 10% and more."""
    store, conservation, _ = tube[formulation]
    gas = [WATER, AIR]
    for k in (0, 1):
        mine = store["material"] == k
        rho, u = store["rho"][mine], store["up"][mine]
        scale = store["P"][mine] + gas[k].gamma * getattr(gas[k], "p_inf", 0.0)
        assert np.max(np.abs(store["P"][mine] - gas[k].pressure(rho, u)) / scale) < 1e-4
        np.testing.assert_allclose(store["cs"][mine], gas[k].sound_speed(rho, u), rtol=1e-4)
    assert conservation["momentum"] < 1e-12
    assert conservation["energy"] < 1e-6  # measured 9.3e-8 (standard) and 3.2e-8 (energy) at n = 500


def test_the_water_air_tube_against_the_exact_solution(tube):
    """n = 100 measured (standard | energy): L1_P / P_water 0.0206 | 0.0139; the waves' positions
    off by -0.059 | 0.039 (rarefaction head), -0.036 | -0.013 (contact), -0.045 | 0.034 (shock) of
    the distance each has travelled."""
    errors = tube["errors"]
    assert errors["energy"]["L1_P"] < 0.8 * errors["standard"]["L1_P"]
    for formulation in ("standard", "energy"):
        for wave in ("head", "contact", "shock"):
            assert abs(errors[formulation][f"rel_error_{wave}"]) < 0.08, (formulation, wave, errors)
        assert errors[formulation]["L1_rho"] < 0.012
    # the exact solution the errors take (Saurel & Abgrall's case): p* and u* of the two materials
    left, right = RiemannState(1000.0, 0.0, 1e9), RiemannState(50.0, 0.0, 1e5)
    p_star, u_star = solve_star(left, right, materials=(RiemannMaterial(4.4, 6e8), RiemannMaterial(1.4)))
    assert p_star == pytest.approx(1.4190477e7, rel=1e-6) and u_star == pytest.approx(482.61, abs=0.01)
    contact = errors["energy"]["x_contact"]
    assert contact == pytest.approx(water_air.INTERFACE + u_star * 2.4e-4, rel=0.01)


def test_the_crossing_finder_interpolates_and_scans_from_either_side():
    x = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    values = np.array([0.0, 2.0, 0.0, 2.0, 0.0])
    assert water_air.crossing(x, values, 1.0, from_right=False) == 0.5
    assert water_air.crossing(x, values, 1.0, from_right=True) == 3.5
    assert math.isnan(water_air.crossing(x, values, 5.0, from_right=True))


def test_the_lagged_pressure_weight_stops_with_a_diagnostic(tmp_path, capsys):
    """x_j = P_j V_j from the previous step feeds a volume error back amplified by
    gamma (P + p_inf) / P (docs/materials.md): the run stops, status unstable, nothing garbled."""
    out = tmp_path / "lagged"
    code = main(water_air.SCENE, ["--set", "sph.weight=lagged", "--no-frames", "--quiet",
                                  "--out", str(out)])
    capsys.readouterr()
    summary = json.loads((out / "summary.json").read_text())
    assert code != 0 and summary["status"].startswith("unstable: time step collapsed"), summary["status"]


def test_a_lagged_volume_weight_restarts_bit_for_bit(tmp_path, capsys):
    """alpha = 0 (x_j = V_j): the stored volumes travel with the snapshot."""
    argv = ["--n", "100", "--t-end", "4e-6", "--set", "sph.weight=lagged", "--set", "sph.weight_alpha=0",
            "--no-frames", "--quiet", "--snapshot-dt", "2e-6"]
    full, stopped, resumed = tmp_path / "full", tmp_path / "stopped", tmp_path / "resumed"
    assert main(water_air.SCENE, argv + ["--out", str(full)]) == 0
    assert main(water_air.SCENE, argv + ["--max-steps", "20", "--out", str(stopped)]) == 0
    last = sorted((stopped / "snapshots").glob("*.hdf5"))[-1]
    assert main(water_air.SCENE, ["--restart", str(last), "--max-steps", "0", "--quiet", "--out",
                                  str(resumed)]) == 0
    capsys.readouterr()
    from tisph.output import io

    a = io.load(sorted((full / "snapshots").glob("*.hdf5"))[-1])
    b = io.load(sorted((resumed / "snapshots").glob("*.hdf5"))[-1])
    assert a.time == b.time
    for name in ("x", "v", "u", "volume"):
        assert np.array_equal(getattr(a.state, name), getattr(b.state, name)), name


@pytest.mark.parametrize("setting, message", [
    (["--set", "eos.p_inf=-1"], "error: eos.p_inf must be >= 0, got -1.0"),
    (["--formulation", "energy-seed"],
     "error: formulation 'energy-seed' takes the equations of state ideal, not material 0's 'stiffened'"),
    (["--formulation", "standard", "--set", "sph.weight=lagged"],
     "error: sph.weight 'lagged' is the energy form's, not 'standard'"),
    (["--set", "sph.h_from=phase"], "error: sph.h_from 'phase' takes its weights from ideal gases")])
def test_bad_stiffened_gas_input_is_refused_in_one_line(setting, message, tmp_path, capsys):
    out = tmp_path / "never"
    assert main(water_air.SCENE, [*setting, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(message) and "\n" not in err, err
    assert not out.exists()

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
HELIUM = eos.IdealGas(5.0 / 3.0)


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


def test_the_default_weight_is_the_pressure_weight_for_the_energy_form_with_a_liquid_only():
    from tisph.numerics.config import SimConfig

    assert SimConfig().volume_weight == "energy"
    assert SimConfig(gamma=1.4, materials=(AIR, HELIUM)).volume_weight == "energy"
    liquid = dict(gamma=4.4, materials=(WATER, AIR))
    assert SimConfig(**liquid).volume_weight == "pressure"
    assert SimConfig(formulation="standard", **liquid).volume_weight == "energy"
    assert SimConfig(weight="energy", **liquid).volume_weight == "energy"
    assert water_air.SCENE.defaults["sph.weight"] == "energy"


@pytest.fixture(scope="module")
def pressure_tube():
    """The energy form with the pressure weight on the tube at n = 100 (t = 2.4e-4 s)."""
    run = tisph.scene("water_air", n=100, set={"sph.weight": "pressure"})
    run.advance(run.params["run.t_end"])
    sim = run.ctx.runs[0].sim
    out = (sim.store.arrays(("up", "m", "rho", "P", "cs", "material", "volume")), sim.conservation(),
           dict(sim.stats.guards), run.errors()["energy"])
    run.close()
    return out


def test_the_pressure_weight_keeps_the_pressure_positive_and_fires_no_guard(pressure_tube):
    """x_j = P_j V_j > 0 with V_j j's volume at the smoothed pressure (docs/physics.md): P_i = y_i > 0
    everywhere (measured lowest 4.5e4 Pa at n = 100, where the seed's weight goes down to -3e7) and
    no guard, momentum and energy kept; its rho_i is i's material's at P_i and u_i and its stored
    volume m_i / rho_i, so P_i and c_i are the equation of state's there (to the last kick's change
    of u).  Its soft liquid puts the waves 16% (contact) and 25% (shock) ahead at n = 100: the bound
    is loose."""
    store, conservation, guards, errors = pressure_tube
    assert store["P"].min() > 0.0 and errors["min_P"] > 0.0
    assert all(count == 0 for count in guards.values()), guards
    assert conservation["momentum"] < 1e-12 and conservation["energy"] < 1e-4  # measured 8.2e-6
    for k, gas in enumerate((WATER, AIR)):
        mine = store["material"] == k
        rho, u, P = store["rho"][mine], store["up"][mine], store["P"][mine]
        scale = P + gas.gamma * getattr(gas, "p_inf", 0.0)  # u kicked since the pass: 1e-4 as above
        assert np.max(np.abs(gas.pressure(rho, u) - P) / scale) < 1e-4
        np.testing.assert_allclose(store["cs"][mine], gas.sound_speed(rho, u), rtol=1e-4)
        np.testing.assert_allclose(store["volume"][mine], store["m"][mine] / rho, rtol=1e-12)
    assert abs(errors["rel_error_head"]) < 0.05 and 0.0 < errors["rel_error_shock"] < 0.4


def test_more_passes_bring_the_pressure_weight_towards_its_fixed_point():
    """sph.weight_iterations: each pass moves the stored volumes towards the fixed point
    y_i = sum_j P_j V_j(P_j) W_ij by the factor g = gamma p_inf / (P + gamma p_inf) (0.725 in the water
    at 1e9 Pa, docs/physics.md): the volumes' change from one pass to the next at the initial density
    solution (the scene's build) with 0, 1 and 2 further passes shrinks by g in the water's interior
    (measured 0.7254 and 0.7250) and by at least g at the contact."""
    volumes = []
    for passes in (0, 1, 2):
        run = tisph.scene("water_air", n=100, set={"sph.weight": "pressure", "sph.weight_iterations": passes})
        a = run.ctx.runs[0].sim.store.arrays(("ids", "volume", "material", "x"))
        order = np.argsort(a["ids"])
        volumes.append(a["volume"][order])
        water, x = a["material"][order] == 0, a["x"][order, 0]
        run.close()
    change = [volumes[k + 1][water] / volumes[k][water] - 1.0 for k in (0, 1)]
    g = 4.4 * 6e8 / (1e9 + 4.4 * 6e8)
    interior = (x[water] > 0.2) & (x[water] < 1.2)
    assert np.min(np.abs(change[0][interior])) > 1e-5
    np.testing.assert_allclose(change[1][interior] / change[0][interior], g, rtol=0.01)
    assert 0.0 < np.max(np.abs(change[1])) < g * np.max(np.abs(change[0]))


def test_a_lagged_volume_weight_restarts_bit_for_bit(stop_and_resume):
    """alpha = 0 (x_j = V_j): the stored volumes travel with the snapshot."""
    argv = ["--n", "100", "--t-end", "4e-6", "--set", "sph.weight=lagged", "--set", "sph.weight_alpha=0",
            "--no-frames", "--quiet", "--snapshot-dt", "2e-6"]
    a, b = stop_and_resume(water_air.SCENE, argv, 20)
    assert a.time == b.time
    for name in ("x", "v", "u", "volume"):
        assert np.array_equal(getattr(a.state, name), getattr(b.state, name)), name


@pytest.mark.parametrize("setting, message", [
    (["--set", "eos.p_inf=-1"], "error: eos.p_inf must be >= 0, got -1.0"),
    (["--formulation", "energy-seed"],
     "error: formulation 'energy-seed' takes the equations of state ideal, not material 0's 'stiffened'"),
    (["--formulation", "standard", "--set", "sph.weight=lagged"],
     "error: sph.weight 'lagged' is the energy form's, not 'standard'"),
    (["--set", "sph.h_from=phase"], "error: sph.h_from 'phase' takes its weights from ideal gases"),
    (["--formulation", "standard", "--set", "sph.weight_iterations=2"],
     "error: sph.weight_iterations applies to the energy form's sph.weight 'pressure', not 'energy' "
     "(standard)"),
    (["--set", "sph.weight_iterations=-1"], "error: sph.weight_iterations must be >= 0, got -1")])
def test_bad_stiffened_gas_input_is_refused_in_one_line(setting, message, tmp_path, capsys):
    out = tmp_path / "never"
    assert main(water_air.SCENE, [*setting, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(message) and "\n" not in err, err
    assert not out.exists()

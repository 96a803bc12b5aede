"""The water drop at rest in air (tisph.scenes.water_drop) and its set-up (tisph.ics.drop): the
lattice per material, the errors of a short --compare run, the energy form's pressure and lagged
weights holding the drop and the seed's not, the start from each formulation's own density, and bad
input refused in one line."""
import json
import math

import numpy as np
import pytest

from tisph.apps._cli import main
from tisph.ics.drop import INNER, OUTER, inside, region_initial_state
from tisph.numerics.eos import IdealGas, StiffenedGas
from tisph.scenes import water_drop

AIR, WATER = IdealGas(1.4), StiffenedGas(4.4, 6.0e8)
#: The short runs below: n = 16 (256 particles, the drop 4 spacings across its radius), half a
#: sound crossing of the drop at the default P0 = 1e9 Pa, outputs every quarter crossing.
SHORT = ["--n", "16", "--set", "water_drop.t_end_crossings=0.5", "--set", "water_drop.output_crossings=0.25",
         "--quiet"]


def run_cli(argv, out):
    assert main(water_drop.SCENE, [*argv, "--out", str(out)]) == 0
    return json.loads((out / "summary.json").read_text())


def test_a_lattice_per_material_at_equal_spacing():
    """Equal volumes on both sides, masses in the density ratio, P0 from each material's own
    equation of state, the disc's points water; the stripe holds half the box."""
    state = region_initial_state(16, materials=(AIR, WATER), rho_outer=1.0, rho_inner=1000.0, pressure=1e5)
    water = state.material == INNER
    assert state.n == 256 and np.all(state.volume == 1.0 / 256)
    assert water.sum() == np.sum(inside(state.x, state.box, radius=0.25)) == 52
    assert np.all(state.m[water] == 1000.0 / 256) and np.all(state.m[~water] == 1.0 / 256)
    rho = state.m / state.volume
    assert np.allclose(WATER.pressure(rho[water], state.u[water]), 1e5, rtol=1e-9)
    assert np.allclose(AIR.pressure(rho[~water], state.u[~water]), 1e5, rtol=1e-12)
    assert np.all(state.h == state.h[0]) and np.all(state.v == 0.0)
    stripe = region_initial_state(8, materials=(AIR, AIR), rho_outer=1.0, rho_inner=10.0, pressure=1.0,
                                  shape="stripe")
    assert np.sum(stripe.material == INNER) == np.sum(stripe.material == OUTER) == 32
    assert np.all(np.abs(stripe.x[stripe.material == INNER, 1] - 0.5) < 0.25)


@pytest.mark.parametrize("argv, message", [
    (["--set", "water_drop.radius=0.5"], "the drop must fit the box: need 0 < radius < 0.5"),
    (["--n", "6", "--set", "water_drop.radius=0.1"], "the drop is narrower than the lattice"),
    (["--set", "water_drop.start=relaxed"], "water_drop.start"),
    (["--set", "water_drop.pressure=-1"], "water_drop.pressure must be > 0"),
])
def test_bad_input_is_refused_in_one_line(argv, message, tmp_path, capsys):
    out = tmp_path / "never"
    assert main(water_drop.SCENE, [*argv, "--out", str(out)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], lines
    assert not out.exists()


@pytest.fixture(scope="module")
def compare(tmp_path_factory):
    out = tmp_path_factory.mktemp("water_drop")
    return out, run_cli([*SHORT, "--compare"], out)


def test_compare_records_both_bounds_and_the_end(compare):
    """At P0 = 1e9 Pa standard SPH leaves the 1% pressure bound at t = 0 (its air next to the water
    sums the water's masses: max |P/P0 - 1| of hundreds, measured 212 at n = 16), while the energy
    form's default weight for a stiffened gas (the pressure weight, P_j V_j on both sides of the
    contact) holds both bounds (measured max |P/P0 - 1| 6.1e-4 over the run, the area -1.2e-4)."""
    out, summary = compare
    errors = summary["errors"]
    assert errors["standard.t_leave_P"] == 0.0
    assert errors["energy.t_leave_P"] is None and errors["energy.t_leave_A"] is None
    for formulation in ("standard", "energy"):
        assert summary["conservation"][formulation]["momentum"] < 1e-12
    assert errors["energy.max_dP_worst"] < 0.003
    assert errors["standard.max_dP_worst"] > 1e4 * errors["energy.max_dP_worst"]
    assert abs(errors["energy.area_error"]) < 1e-3 < abs(errors["standard.area_error"])
    tcross = summary["water_drop"]["t_cross"]
    assert tcross == pytest.approx(0.5 / math.sqrt(4.4 * (1e9 + 6e8) / 1000.0), rel=1e-12)
    assert summary["t_end"] == pytest.approx(0.5 * tcross, rel=1e-9)
    assert summary["pressure_error"]["t"] == pytest.approx([0.0, 0.25 * tcross, 0.5 * tcross], rel=1e-9)
    assert summary["drop_area"]["energy"][0] == 1.0
    assert summary["drop_area"]["energy"][-1] - 1.0 == pytest.approx(errors["energy.area_error"], rel=1e-9)
    rows = (out / "pressure_error.csv").read_text().splitlines()
    assert rows[0] == "t,standard,energy"
    assert len(rows) == 4
    for picture in ("water_drop.png", "pressure_error.png", "drop_area.png"):
        assert (out / picture).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("weight, bound", [
    (["--set", "sph.weight=lagged", "--set", "sph.weight_alpha=0"], 0.003),
    (["--set", "sph.weight=energy"], None)])
def test_the_lagged_volume_weight_holds_the_drop_and_the_seeds_weight_does_not(tmp_path, weight, bound):
    """x_j = V_j (sph.weight = lagged, alpha 0): weights continuous across the contact, the pressure
    within 1% and the area within 1% for half a crossing (measured max |P/P0 - 1| 9e-4, the lattice's
    own kernel-sum error 2.4e-4 times 7 in the water).  The seed's (gamma - 1) m u = (P + gamma
    p_inf) V jumps by 3.6 across the contact: off by 0.90 at t = 0."""
    summary = run_cli([*SHORT, "--formulation", "energy", *weight, "--no-frames"], tmp_path)
    errors = summary["errors"]
    if bound:
        assert errors["t_leave_P"] is None and errors["t_leave_A"] is None
        assert errors["max_dP_worst"] < bound and abs(errors["area_error"]) < 1e-3
    else:
        assert errors["t_leave_P"] == 0.0 and 0.5 < errors["max_dP_worst"] < 1.0


def test_the_own_start_is_at_p0_where_each_formulation_measures_it(tmp_path, compare):
    """water_drop.start = own: standard SPH's u from its own density, so max |P/P0 - 1| = 0 to
    rounding at t = 0 where the lattice start has it above 100."""
    summary = run_cli(["--n", "16", "--formulation", "standard", "--t-end", "0", "--no-frames", "--quiet",
                       "--set", "water_drop.start=own"], tmp_path)
    assert summary["pressure_error"]["standard"][0] < 1e-9
    assert compare[1]["pressure_error"]["standard"][0] > 100

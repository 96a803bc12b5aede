"""sph.weight = continuity (docs/materials.md, "The continuity weight"): a stiffened gas's volume
integrated by the continuity equation, x_j = P_j V_j at that volume, the gases' P_i = y_i.  Measured
against the pressure weight in the same test: the liquid stays on its isentrope, the drop at rest
keeps its initial error; the tube stops with its diagnostic; restarts; bad input."""
import json

import numpy as np
import pytest

import tisph
from tisph.apps._cli import main
from tisph.numerics.eos import StiffenedGas
from tisph.scenes import water_air, water_drop

WATER = StiffenedGas(4.4, 6.0e8)
#: The drop at n = 16 (256 particles) for half a sound crossing, outputs every quarter.
SHORT_DROP = ["--n", "16", "--set", "water_drop.t_end_crossings=0.5", "--set",
              "water_drop.output_crossings=0.25", "--formulation", "energy", "--no-frames", "--quiet"]


def entropy_function(rho, u):
    """A = (P + p_inf) / rho^gamma of the water, constant along its isentropes."""
    return (WATER.pressure(rho, u) + WATER.p_inf) / rho ** WATER.gamma


@pytest.mark.parametrize("weight, bound", [("continuity", 1e-3), ("pressure", None)])
def test_the_integrated_volume_keeps_the_liquid_on_its_isentrope(weight, bound):
    """Eight steps of the tube's rarefaction without viscosity (n = 100; the water near the contact
    expands by 10%): d ln rho_i / dt = (rho_i / P_i) du_i/dt of the pair terms, so A_i of every water
    particle moves only by the leapfrog's error (measured 3.3e-4); the pressure weight's density,
    from the smoothed pressure, leaves its isentrope by 3.7%.  Momentum kept to rounding."""
    run = tisph.scene("water_air", n=100, formulation="energy", set={"sph.weight": weight, "sph.alpha": 0.0})
    sim = run.ctx.runs[0].sim

    def water():
        a = sim.store.arrays(("ids", "rho", "u", "material"))
        order = np.argsort(a["ids"])
        mine = a["material"][order] == 0
        return a["rho"][order][mine], entropy_function(a["rho"][order][mine], a["u"][order][mine])

    rho0, A0 = water()
    for _ in range(8):
        sim.step()
    rho, A = water()
    conservation = sim.conservation()
    run.close()
    assert np.max(np.abs(rho / rho0 - 1.0)) > 0.05
    change = np.max(np.abs(A / A0 - 1.0))
    if bound:
        assert change < bound
    else:
        assert change > 0.01
    assert conservation["momentum"] < 1e-12


def test_the_tube_stops_where_the_rarefied_water_reaches_zero_pressure(tmp_path, capsys):
    """The air beside the contact starts at the smoothed pressure (2.2e8 Pa at n = 500, its own 1e5),
    is thrown ahead of u*, and the stiff water behind it expands past its density at P = 0: the run
    stops with the diagnostic in step 12, status unstable, rather than run on a negative weight."""
    out = tmp_path / "tube"
    assert main(water_air.SCENE, ["--n", "100", "--set", "sph.weight=continuity", "--no-frames", "--quiet",
                                  "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"].startswith("unstable: unstable at step 1"), summary["status"]
    assert "a stiffened gas's pressure is not positive (P = -" in err and "sph.weight = continuity" in err


def test_the_drop_keeps_its_initial_error_with_the_integrated_volume(tmp_path):
    """The drop at rest at 1e9 Pa: with the continuity weight max |P / P0 - 1| stays within 2% of
    its value at t = 0 (2.43e-4, the lattice's kernel-sum error; measured 2.45e-4 at most, +0.9%) and the
    water does not move (area to 1e-8), where the pressure weight's error grows to 6.1e-4 and the
    area changes by 1.2e-4 in the same half crossing (measured at n = 16)."""
    summaries = {}
    for weight in ("continuity", "pressure"):
        out = tmp_path / weight
        assert main(water_drop.SCENE, [*SHORT_DROP, "--set", f"sph.weight={weight}", "--out", str(out)]) == 0
        summaries[weight] = json.loads((out / "summary.json").read_text())
    mine, theirs = summaries["continuity"]["errors"], summaries["pressure"]["errors"]
    first = summaries["continuity"]["pressure_error"]["energy"][0]
    assert mine["max_dP_worst"] <= 1.02 * first and mine["max_dP_worst"] < 3e-4
    assert abs(mine["area_error"]) < 1e-8
    assert theirs["max_dP_worst"] > 2.0 * first and abs(theirs["area_error"]) > 1e-5


def test_the_integrated_volumes_and_rates_restart_bit_for_bit(stop_and_resume):
    """V and d ln rho / dt travel with the snapshot (the volume a state field, the rate a derived one)."""
    argv = ["--n", "100", "--t-end", "4e-6", "--set", "sph.weight=continuity", "--no-frames", "--quiet",
            "--snapshot-dt", "2e-6"]
    a, b = stop_and_resume(water_air.SCENE, argv, 4)
    assert a.time == b.time
    for name in ("x", "v", "u", "volume"):
        assert np.array_equal(getattr(a.state, name), getattr(b.state, name)), name


@pytest.mark.parametrize("scene, setting, message", [
    (water_air.SCENE, ["--formulation", "standard", "--set", "sph.weight=continuity"],
     "error: sph.weight 'continuity' is the energy form's, not 'standard'"),
    ("sod", ["--set", "sph.weight=continuity"],
     "error: sph.weight 'continuity' integrates the volumes of stiffened gases, and this run has none")])
def test_the_continuity_weight_is_refused_where_it_does_not_apply(scene, setting, message, tmp_path, capsys):
    from tisph.scenes import scene_declaration

    out = tmp_path / "never"
    declared = scene_declaration(scene) if isinstance(scene, str) else scene
    assert main(declared, [*setting, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(message) and "\n" not in err, err
    assert not out.exists()

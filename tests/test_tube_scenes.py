"""Sod shock tube and contact discontinuity: errors against exact solutions, both formulations."""
import math

import numpy as np
import pytest

from tisph.numerics.simulation import Simulation
from tisph.scenes import contact, sod
from tisph.scenes.runs import sim_config


class _Run:
    def __init__(self, sim):
        self.sim = sim


def run_scene(scene_module, formulation, **overrides):
    params = scene_module.SCENE.parameters()
    for key, value in overrides.items():
        params.set(key, value)
    if scene_module.SCENE.validate:
        scene_module.SCENE.validate(params)
    sim = Simulation(scene_module.build(params), sim_config(scene_module.SCENE, params, formulation))
    t_end = params["run.t_end"]
    while sim.time < t_end - 1e-12:
        sim.step(min(sim.timestep(), t_end - sim.time))
    return scene_module.evaluate(_Run(sim), params), sim


@pytest.mark.parametrize("formulation", ["standard", "energy"])
def test_sod_l1_density_falls_with_resolution(formulation):
    fine, sim = run_scene(sod, formulation, **{"run.n": 400})
    conservation = sim.conservation()
    sim.close()  # the coarse run reuses its engine
    coarse = run_scene(sod, formulation, **{"run.n": 200})[0]
    order = math.log2(coarse["L1_rho"] / fine["L1_rho"])
    # a shock-capturing scheme converges at first order or a little below at discontinuities
    assert 0.6 < order < 1.6, order
    assert fine["L1_rho"] < 0.009
    assert fine["L1_P"] < 0.009
    assert fine["L1_v"] < 0.03
    assert conservation["energy"] < 1e-4
    assert conservation["momentum"] < 1e-12


def test_energy_form_removes_most_of_the_pressure_blip_at_a_contact():
    """Same state, t = 1: the seed's energy form's blip is at least 3x smaller than standard
    SPH's (the Lagrangian `energy` only 2x: docs/energy-form.md)."""
    standard, _ = run_scene(contact, "standard", **{"run.n": 200})
    energy, _ = run_scene(contact, "energy-seed", **{"run.n": 200})
    assert standard["max_dP"] > 0.3  # the known failure of standard SPH (about 50%)
    assert energy["max_dP"] < standard["max_dP"] / 3.0
    assert energy["max_dP"] < 0.15
    assert energy["max_v_over_c"] < 0.02


def test_constant_h_removes_the_rest_of_the_blip_in_the_energy_form():
    """The seed: with constant h there is no jump at the interface (about 2-3% left)."""
    energy, _ = run_scene(contact, "energy-seed", **{"run.n": 200, "contact.constant_h": True})
    assert energy["max_dP"] < 0.04


def test_a_run_keeps_its_colour_in_every_profile_panel(tmp_path, monkeypatch):
    """The q panel holds only the energy form's particles: they keep the energy form's colour."""
    from matplotlib.colors import to_hex
    from matplotlib.figure import Figure

    from tisph.scenes.profiles import plot_profiles

    drawn = []
    save = Figure.savefig
    monkeypatch.setattr(Figure, "savefig", lambda fig, *a, **k: (drawn.append(fig), save(fig, *a, **k))[1])
    x = np.linspace(0.0, 1.0, 5)
    plain = {name: x for name in ("rho", "P", "v", "u")}
    plot_profiles(tmp_path / "p.png", [("standard", x, plain), ("energy", x, dict(plain, q=x))], None, "t")
    first, *_, q_panel = drawn[0].axes
    colours = {line.get_label(): to_hex(line.get_color()) for line in first.lines}
    assert [to_hex(line.get_color()) for line in q_panel.lines] == [colours["energy"]]
    assert colours["energy"] != colours["standard"]


def test_the_l1_errors_are_undefined_over_a_state_with_a_volume_that_is_not_positive():
    """Volume weights of 1, 1, 2 give the weighted mean |error|; a negative or non-finite volume (the
    state an unstable run stopped in) gives NaN, null in summary.json, not a number from it."""
    x = np.array([0.6, 1.0, 1.4])
    exact = {name: np.zeros(3) for name in ("rho", "P", "v")}
    fields = {"rho": np.array([1.0, 2.0, 4.0]), "P": np.ones(3), "v": np.zeros(3),
              "volume": np.array([1.0, 1.0, 2.0])}
    assert sod.l1_errors(x, fields, exact) == {"L1_rho": 11.0 / 4.0, "L1_P": 1.0, "L1_v": 0.0}
    for bad in (-1.0, math.nan):
        fields["volume"][1] = bad
        assert all(math.isnan(v) for v in sod.l1_errors(x, fields, exact).values())

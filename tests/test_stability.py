"""Stability suite: every case at tiny resolution ends finite or with a clean, explained stop."""
import csv
import math
import re

import pytest

from tisph.tools import stability

pytestmark = pytest.mark.slow  # pytest -m 'not slow' leaves this file out (README)

CLEAN_STOP = re.compile(r"^stopped: (unstable at step \d+, t = \S+: .+|time step collapsed at step \d+, .+"
                        r"|a support radius .+ reaches half the periodic box .+)$")


@pytest.fixture(scope="module")
def energy_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("stability")
    results = stability.run_suite(list(stability.CASES), ["energy"], quick=True, wall_limit=120.0,
                                  step_limit=20_000, out=out, quiet=True)
    return out, results


def test_every_case_finishes_finite_or_stops_cleanly(energy_results):
    _, results = energy_results
    assert [r.case for r in results] == [c.name for c in stability.CASES]
    for r in results:
        assert r.finished or CLEAN_STOP.match(r.result), r.result
        assert r.steps >= 1
        assert r.momentum_drift < 1e-12
        if r.finished:
            assert r.t_reached == pytest.approx(r.t_end, rel=1e-12)
            assert r.errors and all(math.isfinite(v) for v in r.errors.values())
            assert r.energy_drift < 0.05


def test_seed_energy_form_blast_loses_its_smoothing_lengths_and_the_energy_form_does_not(energy_results):
    """The seed's equations with H from U/q: a cold particle beside the hot ones gets a volume
    U/q 1e7 times too small, so H does not converge (docs/energy-form.md): at 12x12 in 9 steps
    of 1346 (measured), at 64x64 in 10 steps running, which stops the run at step 8.  The
    energy form takes H from the number density and converges every step."""
    _, results = energy_results
    energy = next(r for r in results if r.case == "sedov")
    seed = stability.run_case(stability.CASES[0], "energy-seed", True, 120.0, 20_000)
    assert seed.h_unconverged_steps >= 5
    assert energy.finished
    assert energy.h_unconverged_steps == 0
    assert energy.steps < seed.steps / 3  # the seed's collapsing supports shrink its dt
    assert 0.0 < energy.errors["L1_rho"] < 0.5


def test_the_energy_form_fires_no_guard_on_the_contacts(energy_results):
    """1:100 and 1:1000 contacts (quick resolutions): no kick limit, no u floor, every H
    converged (at the default resolutions too: docs/energy-form.md)."""
    _, results = energy_results
    contacts = [r for r in results if r.case.startswith("contact")]
    assert [r.case for r in contacts] == ["contact100", "contact1000", "contact4"]
    for r in contacts:
        assert r.finished, r.result
        assert not any(r.guards.values()), r.guards
        assert r.h_unconverged_steps == 0


def test_outputs_have_a_row_per_case_and_formulation(energy_results):
    out, results = energy_results
    with open(out / "stability.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["case"], r["formulation"]) for r in rows] == [(c.name, "energy") for c in stability.CASES]
    text = (out / "stability.md").read_text()
    assert sum(line.startswith("| energy |") for line in text.splitlines()) == len(stability.CASES)


def test_a_failing_case_is_recorded_not_raised():
    def explode(quick):
        raise ZeroDivisionError("boom")

    r = stability.run_case(stability.Case("broken", "raises", explode), "standard", True, 10.0, 10)
    assert r.result == "crashed: ZeroDivisionError: boom"
    assert r.steps == 0


def test_wall_clock_limit_stops_a_run_cleanly():
    case = next(c for c in stability.CASES if c.name == "cold_shear")
    r = stability.run_case(case, "standard", True, 1e-9, 10)
    assert r.result == "stopped: wall-clock limit 1e-09 s at t = 0"
    assert r.steps == 0 and math.isnan(r.min_dt)


def test_bad_arguments_are_rejected(capsys):
    assert stability.main(["--quick", "--cases", "nope"]) == 2
    assert "unknown case 'nope'" in capsys.readouterr().err


def test_a_scene_case_is_the_scene_run_of_the_command_line(energy_results, tmp_path):
    """contact4 is the contact scene with its --set overrides, through the same runner: the
    same errors as ``python -m tisph.apps.contact`` with those options, to the last bit."""
    import json

    from tisph.apps import _cli
    from tisph.scenes import contact

    _, results = energy_results
    suite = next(r for r in results if r.case == "contact4")
    case = next(c for c in stability.CASES if c.name == "contact4")
    argv = ["--formulation", "energy", "--no-frames", "--quiet", "--out", str(tmp_path)]
    for text in case.quick_sets:
        argv += ["--set", text]
    assert _cli.main(contact.SCENE, argv) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert suite.errors == summary["errors"] and suite.steps == summary["steps"]
    assert suite.errors["max_dP"] > 0.0


def test_the_energy_form_holds_the_2d_contacts_of_ideal_gases_at_rest(energy_results):
    """The stripes at 1:10, 1:100 and 1:1000 on one lattice (equal volumes): the energy form's
    weights (gamma - 1) m u = P V are the same on both sides, so the state is its discrete
    equilibrium and the particles stay at rest to rounding (quick: n = 8, two steps); the water
    stripe finishes without a guard, its default weight for a stiffened gas (the pressure weight,
    P V on both sides) within 1e-2 of P0 (measured 6.8e-4; the seed's weight is 0.285 off at
    n = 32, docs/materials.md)."""
    _, results = energy_results
    stripes = {r.case: r for r in results if "stripe" in r.case}
    assert list(stripes) == ["stripe10", "stripe100", "stripe1000", "water_stripe"]
    for name in ("stripe10", "stripe100", "stripe1000"):
        r = stripes[name]
        assert r.finished and r.n_particles == 64, r.result
        assert r.errors["max_v_over_c"] < 1e-12 and r.errors["max_dP"] < 1e-3, r.errors
    water = stripes["water_stripe"]
    assert water.finished and not any(water.guards.values()), (water.result, water.guards)
    assert water.errors["max_dP"] < 1e-2


def test_a_formulation_without_the_cases_equation_of_state_is_refused_not_run():
    case = next(c for c in stability.CASES if c.name == "water_stripe")
    r = stability.run_case(case, "energy-seed", True, 10.0, 10)
    assert r.result.startswith("refused: formulation 'energy-seed' takes the equations of state ideal, "
                               "not material 1's 'stiffened'"), r.result
    assert r.steps == 0 and r.n_particles == 64

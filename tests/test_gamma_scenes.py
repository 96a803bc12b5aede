"""The two-gamma scenes (gamma_sod, gamma_contact) from the command line: their errors, their
materials in summary.json and config.toml, bad material input refused before any work, and the
starts and file readers that must keep each particle's material."""
import json
import math
import tomllib

import numpy as np
import pytest

from tisph.apps._cli import main
from tisph.scenes import gamma_contact, gamma_sod
from tisph.scenes.runs import sim_config

AIR_HELIUM = [{"gamma": 1.4, "kind": "ideal"}, {"gamma": 5.0 / 3.0, "kind": "ideal"}]


def run_cli(scene, argv, tmp_path, capsys):
    out = tmp_path / scene.SCENE.name
    code = main(scene.SCENE, [*argv, "--compare", "--quiet", "--out", str(out)])
    capsys.readouterr()
    assert code == 0
    return out, json.loads((out / "summary.json").read_text())


def test_two_gamma_shock_tube_from_the_command_line(tmp_path, capsys):
    """n = 100, t = 0.2 measured L1_rho 0.0187 (standard) and 0.0229 (energy), L1_P 0.022 and 0.029;
    at this n two supports around the contact reach the shock (contact_dP about 0.5 for both)."""
    out, summary = run_cli(gamma_sod, ["--n", "100"], tmp_path, capsys)
    assert summary["materials"] == AIR_HELIUM
    assert summary["t_end"] == pytest.approx(0.2, abs=1e-12)
    assert tomllib.loads((out / "config.toml").read_text())["eos1"]["gamma"] == pytest.approx(5.0 / 3.0)
    assert (out / "profile.png").stat().st_size > 10_000
    for formulation in ("standard", "energy"):
        keys = ("L1_rho", "L1_P", "L1_v", "contact_dP")
        errors = {k: summary["errors"][f"{formulation}.{k}"] for k in keys}
        assert all(math.isfinite(v) for v in errors.values()), errors
        assert errors["L1_rho"] < 0.035 and errors["L1_P"] < 0.045 and errors["L1_v"] < 0.11, errors
        assert errors["contact_dP"] < 0.8, errors
        assert summary["conservation"][formulation]["momentum"] < 1e-12
        assert summary["conservation"][formulation]["energy"] < 5e-5


def test_two_gamma_contact_at_rest_the_energy_form_beats_standard_sph(tmp_path, capsys):
    """n = 200, t = 0.3, H from phase weights (the scene's default): max |P/P0 - 1| measured 0.0035
    with the energy form and 0.231 with standard SPH, 65 times more; asserted: 20 times."""
    _, summary = run_cli(gamma_contact, ["--n", "200", "--t-end", "0.3", "--no-frames"], tmp_path, capsys)
    errors = summary["errors"]
    assert summary["materials"] == AIR_HELIUM
    assert summary["n_particles"] == 200 + 28  # 200 x 0.138 rounds to 28
    assert errors["energy.max_dP"] < 0.008
    assert errors["energy.max_v_over_c"] < 0.03
    assert errors["standard.max_dP"] > 20 * errors["energy.max_dP"]
    for formulation in ("standard", "energy"):
        assert summary["conservation"][formulation]["momentum"] < 1e-12


@pytest.mark.parametrize("setting, message", [
    ("eos1.gamma=1", "error: eos1.gamma must be > 1, got 1.0"),
    ("eos2.gamma=1.5", "error: unknown parameter 'eos2.gamma'"),
    ("eos.gamma=0.5", "error: eos.gamma must be > 1, got 0.5")])
def test_bad_material_input_is_refused_in_one_line_before_any_work(setting, message, tmp_path, capsys):
    out = tmp_path / "never"
    assert main(gamma_sod.SCENE, ["--set", setting, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(message) and "\n" not in err
    assert not out.exists()


def test_the_swift_export_names_the_gammas_it_cannot_hand_over(tmp_path, capsys):
    """SWIFT's planetary equation of state has one ideal gas (docs/materials.md): two gammas are
    refused in one line, and nothing is written."""
    out = tmp_path / "swift"
    assert main(gamma_contact.SCENE, ["--export-swift", str(out), "--n", "50"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: --export-swift: SWIFT's planetary equation of state has one ideal gas")
    assert "gamma 1.4 | 1.667" in err and "\n" not in err
    assert not out.exists()


def test_a_one_material_scene_has_no_material_keys_or_ids():
    from tisph.scenes import sod

    params = sod.SCENE.parameters()
    assert "eos1.gamma" not in params and sod.SCENE.material_table(params) == ()
    assert sod.build(params).material is None
    assert sim_config(sod.SCENE, params, "energy").materials == ()


def test_the_relaxed_start_keeps_the_material_ids():
    scene = gamma_contact.SCENE
    params = scene.parameters()
    settings = {"run.n": 100, "gamma_contact.start": "relaxed", "gamma_contact.relax_cycles": 2}
    for key, value in settings.items():
        params.set(key, value)
    state = scene.build(params)
    assert np.array_equal(state.material, (state.x[:, 0] >= 1.0).astype(np.int32))
    relaxed = scene.prepare(state, params, sim_config(scene, params, "energy"))
    by_id = dict(zip(state.ids, state.material))
    assert np.array_equal(relaxed.material, [by_id[i] for i in relaxed.ids])


def test_blob_particle_removal_keeps_material_ids():
    from tisph.numerics.state import ParticleState
    from tisph.scenes.blob import PHASE_CLOUD, PHASE_WIND, separate_phases

    x = np.linspace(0.0, 1.0, 40, endpoint=False)[:, None]
    cloud = np.abs(x[:, 0] - 0.5) < 0.1
    state = ParticleState(x=x, v=np.zeros_like(x), m=np.full(40, 0.025), u=np.ones(40), h=np.full(40, 0.1),
                          box=np.ones(1), extra={"phase": np.where(cloud, PHASE_CLOUD, PHASE_WIND)},
                          material=cloud.astype(np.int32))
    kept = separate_phases(state, 1.5, 1.0)
    assert kept.n < state.n
    assert np.array_equal(kept.material, (kept.extra["phase"] == PHASE_CLOUD).astype(np.int32))


def test_swift_files_give_back_their_material_ids(tmp_path):
    from tisph.output import swift

    params = gamma_sod.SCENE.parameters()
    params.set("run.n", 50)
    state = gamma_sod.build(params)
    swift.write_ics(tmp_path / "ics.hdf5", state, "cubic", 1.4)
    read = swift.read_state(tmp_path / "ics.hdf5", kernel="cubic")
    assert np.array_equal(read.material, state.material)

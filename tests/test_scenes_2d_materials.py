"""The 2D scenes of two gases (gamma_square, shock_bubble) from the command line at small n: their
materials, errors and conservation in summary.json, their pictures, and the shock-bubble's refusal
of a helium gamma that its variant does not have."""
import json
import math

import numpy as np
import pytest

from tisph.apps._cli import main
from tisph.scenes import gamma_square, shock_bubble

SQUARE_GASES = [{"gamma": 5.0 / 3.0, "kind": "ideal"}, {"gamma": 1.4, "kind": "ideal"}]
AIR_HELIUM = [{"gamma": 1.4, "kind": "ideal"}, {"gamma": 1.648, "kind": "ideal"}]


def run_cli(scene, argv, out, capsys):
    code = main(scene.SCENE, [*argv, "--compare", "--quiet", "--out", str(out)])
    capsys.readouterr()
    assert code == 0
    return json.loads((out / "summary.json").read_text())


def png_size(path) -> tuple:
    """(width, height) from a PNG's header."""
    header = path.read_bytes()[:24]
    assert header[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(header[16:20], "big"), int.from_bytes(header[20:24], "big")


def test_two_gamma_square_from_the_command_line(tmp_path, capsys):
    """n = 16, t = 0.25: both formulations' rho_l1 and v_rms finite and the square's picture drawn."""
    out = tmp_path / "gamma_square"
    summary = run_cli(gamma_square, ["--n", "16", "--t-end", "0.25"], out, capsys)
    assert summary["materials"] == SQUARE_GASES
    assert summary["n_particles"] == 16 * 16 - 8 * 8 + 16 * 16  # the square holds 4 times the density
    for formulation in ("standard", "energy"):
        errors = {k: summary["errors"][f"{formulation}.{k}"] for k in ("rho_l1", "v_rms")}
        assert all(math.isfinite(v) for v in errors.values()), errors
        assert errors["rho_l1"] < 0.4 and errors["v_rms"] < 0.1, errors
        assert summary["conservation"][formulation]["momentum"] < 1e-12
    width, height = png_size(out / "gamma_square.png")
    assert width % 2 == 0 and height % 2 == 0


def test_shock_bubble_from_the_command_line(tmp_path, capsys):
    """n = 8, t = 0.6 (the refracted shock has crossed the helium at 0.45): the interfaces recorded
    at every output, V_ui and V_di finite (V_j's window opens at 0.77: none), frames of the
    material showing both gases, the montage at two times."""
    out = tmp_path / "shock_bubble"
    summary = run_cli(shock_bubble, ["--n", "8", "--t-end", "0.6", "--field", "material",
                                     "--set", "run.resolution=256",
                                     "--set", "shock_bubble.montage_times=0.3,0.6"], out, capsys)
    assert summary["materials"] == AIR_HELIUM
    errors = summary["errors"]
    for formulation in ("standard", "energy"):
        for name in ("V_ui", "V_di"):
            assert math.isfinite(errors[f"{formulation}.{name}"]), (name, errors)
            published = summary["shock_bubble"]["published_c0"][name]["computed"]
            assert errors[f"{formulation}.rel_error_{name}"] == pytest.approx(
                errors[f"{formulation}.{name}"] / published - 1)
        assert errors[f"{formulation}.V_j"] is None
        assert summary["conservation"][formulation]["momentum"] < 1e-12
        upstream = summary["interface_upstream"][formulation]
        assert len(upstream) == len(summary["interface_upstream"]["t"]) == 13
        assert upstream[-1] > upstream[0]  # the shock pushes the helium downstream
    frames = sorted((out / "frames").glob("*.png"))
    assert len(frames) == 13
    width, height = png_size(frames[-1])
    assert width % 2 == 0 and height % 2 == 0
    import matplotlib.image
    import matplotlib.pyplot as plt

    panels = matplotlib.image.imread(frames[-1])[:, :256, :3].reshape(-1, 3)  # the runs, not the bar
    cmap = plt.get_cmap(shock_bubble.FIELD_CMAPS["material"])
    for name, fractions in (("air", np.linspace(0.0, 0.1, 11)), ("helium", np.linspace(0.8, 1.0, 21))):
        colours = np.asarray([cmap(f)[:3] for f in fractions])
        distance = np.abs(panels[:, None, :] - colours[None, :, :]).max(axis=2).min(axis=1)
        assert np.any(distance < 0.02), f"no pixel of {name}"
    assert png_size(out / "shock_bubble_frames.png")[0] > 300


def test_shock_bubble_refuses_a_helium_gamma_of_another_variant(tmp_path, capsys):
    code = main(shock_bubble.SCENE, ["--set", "eos1.gamma=1.5", "--out", str(tmp_path / "run")])
    assert code != 0
    assert "got eos1.gamma = 1.5" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_the_pure_helium_variant_takes_its_gamma():
    from tisph.scenes.base import scene_parameters

    params, _ = scene_parameters(shock_bubble.SCENE, sets=("shock_bubble.variant=pure",))
    assert params["eos1.gamma"] == pytest.approx(5.0 / 3.0)


def test_a_water_column_hit_by_a_shock_runs_for_both_formulations(tmp_path, capsys):
    """shock_bubble.variant = water (tisph.ics.shock_bubble.LIQUIDS): the column a stiffened gas
    833 times as dense as the air on the air's lattice spacing, Mach 1.47; n = 8, t = 0.2 (the
    shock is inside the column from t = 0.068): both finish with momentum kept, the column's
    upstream edge pushed downstream and its edges' shifts in summary.json."""
    from tisph.ics.shock_bubble import LIQUIDS, shock_bubble_initial_state

    out = tmp_path / "water"
    summary = run_cli(shock_bubble, ["--n", "8", "--t-end", "0.2", "--no-frames",
                                     "--set", "shock_bubble.variant=water"], out, capsys)
    p_inf = LIQUIDS["water"]["p_inf"]
    assert p_inf == pytest.approx(6e8 / 141855.0)
    assert summary["materials"] == [{"gamma": 1.4, "kind": "ideal"},
                                    {"gamma": 4.4, "p_inf": p_inf, "kind": "stiffened"}]
    for formulation in ("standard", "energy"):
        assert summary["runs"][formulation]["status"] == "ok"
        assert summary["conservation"][formulation]["momentum"] < 1e-12
        assert 0.0 < summary["errors"][f"{formulation}.dx_ui"] < 0.1
    state = shock_bubble_initial_state(8, variant="water")
    water, air = state.material == 1, state.material == 0
    assert np.max(state.m[water]) / np.max(state.m[air]) == pytest.approx(1000.0 / 1.2, rel=1e-12)
    rho = state.m / state.volume
    np.testing.assert_allclose(rho[water], 1000.0 / 1.2, rtol=1e-12)
    assert sorted(set(np.round(rho[air], 4))) == [1.0, round(shock_bubble_normal_shock_rho(1.47), 4)]


def shock_bubble_normal_shock_rho(mach: float) -> float:
    """The air's density behind a normal shock of Mach ``mach`` (gamma 1.4, Rankine-Hugoniot)."""
    return (2.4 * mach ** 2) / (0.4 * mach ** 2 + 2.0)

"""Work-precision report: the equal-time comparison and the quick ladder end to end."""
import csv
import math

import pytest

from tisph.tools import report

pytestmark = pytest.mark.slow  # pytest -m 'not slow' leaves this file out (README)


def test_equal_time_winner_interpolates_log_error_against_log_time():
    points = {"a": [(1.0, 1e-1), (10.0, 1e-2)], "b": [(2.0, 5e-2), (20.0, 1e-2)],
              "c": [(3.0, 1.0)]}  # one point: no curve, left out
    verdict = report.equal_time_winner(points)
    T = math.sqrt(2.0 * 10.0)
    assert verdict["time"] == pytest.approx(T, rel=1e-12)
    assert verdict["errors"]["a"] == pytest.approx(0.1 / T, rel=1e-12)
    slope = math.log(0.2) / math.log(10.0)
    assert verdict["errors"]["b"] == pytest.approx(0.05 * (T / 2.0) ** slope, rel=1e-12)
    assert set(verdict["errors"]) == {"a", "b"}
    assert verdict["winner"] == "a" and verdict["method"] == "interpolated"


def test_without_overlap_the_power_law_fits_are_compared_at_the_mean_time():
    verdict = report.equal_time_winner({"a": [(1.0, 0.1), (2.0, 0.05)], "b": [(5.0, 0.1), (9.0, 0.01)]})
    T = 90.0 ** 0.25  # geometric mean of 1, 2, 5, 9
    assert verdict["method"] == "power-law fit"
    assert verdict["time"] == pytest.approx(T, rel=1e-12)
    assert verdict["errors"]["a"] == pytest.approx(0.1 / T, rel=1e-12)
    slope = math.log(0.1) / math.log(9.0 / 5.0)
    assert verdict["errors"]["b"] == pytest.approx(0.1 * (T / 5.0) ** slope, rel=1e-12)
    assert verdict["winner"] == "a"
    assert report.equal_time_winner({"a": [(1.0, 0.1)]})["winner"] is None


def test_the_verdict_names_every_error_lowest_first_and_marks_a_quick_ladder():
    plan = next(p for p in report.PLANS if p.scene == "contact")
    verdict = {"time": 1.84, "errors": {"standard": 0.538, "energy": 0.267, "energy-seed": 0.115},
               "winner": "energy-seed", "method": "interpolated"}
    text = report.verdict_sentence(verdict, plan, "step", quick=False)
    assert text == ("At equal step time (1.84 s; log-log interpolation inside the common range) the lowest "
                    "max_dP is energy-seed's, 0.115 (then energy 0.267, standard 0.538).")
    assert report.verdict_sentence(verdict, plan, "step", quick=True).endswith(f"({report.QUICK_CAVEAT}.)")
    empty = {"time": None, "errors": {}, "winner": None, "method": None}
    assert report.verdict_sentence(empty, plan, "step", quick=True).startswith("No formulation has two rungs")


def test_quick_report_has_a_row_per_scene_formulation_and_rung_and_its_work_grows_with_n(tmp_path, capsys):
    scenes = [p.scene for p in report.available_plans()]
    formulations = ["standard", "energy"]
    code = report.main(["--quick", "--out", str(tmp_path), "--formulations", ",".join(formulations)])
    assert code == 0
    total = 3 * len(scenes) * len(formulations)
    progress = [line for line in capsys.readouterr().out.splitlines() if line.startswith("[")]
    assert len(progress) == total and progress[-1].startswith(f"[{total:3d}/{total}]")
    with open(tmp_path / "report.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    keys = sorted((r["scene"], r["formulation"], int(r["n"])) for r in rows)
    expected = sorted((p.scene, f, n) for p in report.PLANS if p.scene in scenes
                      for f in formulations for n in p.quick_rungs)
    assert keys == expected
    for r in rows:
        assert r["status"] == "ok"
        if r["scene"] in ("kh", "blob"):  # their figures are taken at t = 1.5 and 2 tau_KH
            assert r["error"] == "" and r["figure"] == ""
        else:
            assert 0.0 < float(r["error"]) < 1.0
        assert float(r["wall_seconds"]) > 0.0
        assert float(r["startup_seconds"]) > 0.0
        assert float(r["momentum_drift"]) < 1e-12
    # the work (particle-steps) grows along every ladder; its time is the machine's, not asserted
    for scene in scenes:
        for f in formulations:
            ladder = sorted((int(r["n"]), int(r["n_particles"]) * int(r["steps"])) for r in rows
                            if r["scene"] == scene and r["formulation"] == f)
            work = [w for _, w in ladder]
            assert all(b > a for a, b in zip(work, work[1:])), f"{scene} {f}: particle-steps {ladder}"
    assert all(float(r["step_seconds"]) > 0.0 for r in rows)
    text = (tmp_path / "report.md").read_text()
    table_rows = [line for line in text.splitlines() if line.startswith("| standard |")
                  or line.startswith("| energy |")]
    assert len(table_rows) == total
    sections = {part.split("\n", 1)[0]: part for part in text.split("\n## ")[1:]}
    assert sorted(sections) == sorted(scenes)
    for scene in ("sod", "contact", "square"):  # kh and blob have no error figure at the quick t_end
        assert "At equal step time (" in sections[scene] and report.QUICK_CAVEAT in sections[scene]
    for scene in scenes:
        assert "Start-up before each ladder" in sections[scene]
    for scene in ("sod", "square"):
        assert (tmp_path / f"{scene}.png").stat().st_size > 1000


def test_unknown_scene_or_formulation_is_a_one_line_error(tmp_path, capsys):
    assert report.main(["--quick", "--out", str(tmp_path), "--scenes", "nope"]) == 2
    assert "unknown scene 'nope' (choose from sod, contact, square" in capsys.readouterr().err
    assert report.main(["--quick", "--out", str(tmp_path), "--formulations", "sph2"]) == 2
    assert "unknown formulation 'sph2'" in capsys.readouterr().err

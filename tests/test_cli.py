"""The command-line contract: outputs of a run, one-line errors with exit status 2, unstable runs."""
import json
import logging
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from tisph.apps._cli import main, parse
from tisph.apps._errors import EXIT_BAD_INPUT, EXIT_UNSTABLE
from tisph.scenes import SCENES, contact, scene_declaration, sod


def run_main(scene, argv, capsys):
    code = main(scene.SCENE, argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_sod_run_writes_summary_config_and_profile(tmp_path, capsys):
    out = tmp_path / "sod"
    code, stdout, _ = run_main(sod, ["--n", "100", "--out", str(out), "--formulation", "standard"], capsys)
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in ("scene", "formulation", "kernel", "dim", "n_particles", "steps", "t_end", "wall_seconds",
                "errors", "conservation", "versions", "status"):
        assert key in summary
    assert summary["status"] == "ok"
    assert summary["n_particles"] == 100 + 12  # 100 x 0.125 rounds to 12
    assert summary["t_end"] == pytest.approx(0.2, abs=1e-12)
    assert 0.0 < summary["errors"]["L1_rho"] < 0.03
    assert summary["versions"]["taichi"] == "1.7.4"
    config = tomllib.loads((out / "config.toml").read_text())
    assert config["run"]["n"] == 100
    assert config["sph"]["formulation"] == "standard"
    assert config["eos"]["gamma"] == 1.4
    assert (out / "profile.png").stat().st_size > 10_000
    assert "errors: L1_rho" in stdout and "wall time" in stdout
    # the closing line splits the wall time at the last step, where the progress line ends
    closing = re.search(r"wall time ([\d.]+) s \(([\d.]+) s after the last step", stdout)
    assert closing and 0.0 <= float(closing.group(2)) <= float(closing.group(1))


BAD_INPUTS = [
    (["--video", "sod.mp4"], "--video: the sod scene draws no frames"),
    (["--max-wall", "-1"], "--max-wall must be >= 0, got -1.0"),
    (["--formulation", "sph2"], "unknown formulation 'sph2'"),
    (["--formulation", "energy-gradh"], "formulation 'energy-gradh' is now called 'energy'"),
    (["--formulation", "energy", "--set", "sph.h_continuous=true"],
     "sph.h_continuous applies to the symmetrised formulations (standard, energy-seed), not 'energy'"),
    (["--set", "sph.h_from=mass"], "unknown sph.h_from 'mass' (choose from formulation, number, phase)"),
    (["--formulation", "standard-gradh", "--set", "sph.h_from=phase"],
     "sph.h_from 'phase' applies to the symmetrised formulations (standard, energy-seed) and energy, "
     "not 'standard-gradh'"),
    (["--set", "sph.h_phase_max=0.5"], "sph.h_phase_max"),
    (["--set", "sph.conductivity=0.1", "--set", "sph.conductivity_signal=shear"],
     "unknown sph.conductivity_signal 'shear' (choose from pressure, velocity)"),
    (["--kernel", "gauss"], "unknown kernel 'gauss'"),
    (["--set", "sph.nonsense=1"], "unknown parameter 'sph.nonsense'"),
    (["--n", "-5"], "--n must be >= 1, got -5"),
    (["--n", "0"], "--n must be >= 1, got 0"),
    (["--n", "abc"], "invalid value for run.n: 'abc' (expected an integer)"),
    (["--n", "16"], "a support radius (1.2) reaches half the periodic box (2): too few particles"),
    (["--set", "eos.gamma=1.0"], "eos.gamma must be > 1, got 1.0"),
    (["--set", "eos.gamma=0.5"], "eos.gamma must be > 1, got 0.5"),
    (["--t-end", "-1"], "--t-end must be >= 0, got -1.0"),
    (["--t-end", "soon"], "invalid value for run.t_end: 'soon' (expected a number)"),
    (["--frobnicate"], "unrecognized arguments: --frobnicate"),
    (["--set", "sod.rho_left"], "--set expects key=value, got 'sod.rho_left'"),
]


@pytest.mark.parametrize("argv,message", BAD_INPUTS)
def test_bad_input_gives_one_line_error_exit_2_and_writes_nothing(argv, message, tmp_path, capsys):
    out = tmp_path / "never"
    code, stdout, stderr = run_main(sod, argv + ["--out", str(out)], capsys)
    assert code == EXIT_BAD_INPUT
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert message in lines[0]
    assert not out.exists()


def test_bad_input_through_the_real_command_line(tmp_path):
    out = tmp_path / "never"
    proc = subprocess.run([sys.executable, "-m", "tisph.apps.contact", "--n", "-3", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines()[-1] == "error: --n must be >= 1, got -3"
    assert not out.exists()


def test_unstable_run_stops_with_a_diagnostic_and_says_why_in_the_summary(tmp_path, capsys):
    out = tmp_path / "unstable"
    argv = ["--n", "100", "--out", str(out), "--set", "sph.guard=false", "--set", "sph.cfl=1.0",
            "--set", "sph.acc_cfl=10", "--set", "sod.p_left=1e6", "--set", "sph.alpha=0"]
    code, _, stderr = run_main(sod, argv, capsys)
    assert code == EXIT_UNSTABLE
    assert "error: " in stderr and ("unstable" in stderr or "collapsed" in stderr)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"].startswith("unstable: ")
    assert "step" in summary["status"] and "t = " in summary["status"]


def test_help_lists_every_option_and_parameter_with_defaults(capsys):
    with pytest.raises(SystemExit) as info:
        main(contact.SCENE, ["--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    for flag in ("--formulation", "--n", "--t-end", "--max-steps", "--out", "--no-frames", "--video",
                 "--set"):
        assert flag in text
    assert "contact.density_ratio = 4.0\n      density of the dense side over the light side" in text
    assert "sph.eta = 1.2\n      support radius H = 2 eta" in text
    assert "sph.formulation = energy\n" in text  # plain values, not Python reprs


#: A small resolution per registered scene (tisph.scenes.SCENES) for the runs below.
SMALL_N = {"sod": 32, "contact": 16, "square": 8, "kh": 8, "blob": 10, "gamma_sod": 32,
           "gamma_contact": 32, "gamma_square": 8, "shock_bubble": 8, "water_air": 32, "water_drop": 8}


@pytest.mark.parametrize("scene_name", SCENES)
def test_every_parameter_of_every_scene_has_a_meaning(scene_name):
    params = scene_declaration(scene_name).parameters()
    missing = [key for key in params if not params.describe(key)]
    assert missing == []


@pytest.mark.parametrize("scene_name", SCENES)
def test_no_frames_writes_no_picture_in_any_scene(scene_name, tmp_path):
    """``--no-frames`` skips every picture a scene draws (frames, video, plots) and nothing else."""

    n = SMALL_N[scene_name]
    scene = scene_declaration(scene_name)
    code = main(scene, ["--n", str(n), "--max-steps", "2", "--no-frames", "--quiet", "--out", str(tmp_path)])
    assert code == 0
    written = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*") if p.is_file())
    pictures = [p for p in written if p.rsplit(".", 1)[-1] in ("png", "jpg", "mp4", "gif")]
    assert pictures == [], f"{scene_name} wrote {pictures} under --no-frames"
    assert "summary.json" in written and "config.toml" in written
    assert json.loads((tmp_path / "summary.json").read_text())["scene"] == scene_name


@pytest.mark.parametrize("scene_name, n",
                         [("sod", 400), ("contact", 200), ("square", 40), ("kh", 48), ("blob", 24)])
def test_dry_run_sizes_the_run_and_writes_nothing(scene_name, n, tmp_path, capsys):
    import re

    scene = scene_declaration(scene_name)
    out = tmp_path / "run"
    assert main(scene, ["--n", str(n), "--dry-run", "--out", str(out)]) == 0
    assert not out.exists()
    line = capsys.readouterr().out.strip().splitlines()[-1]
    match = re.search(r"about ([\d,]+) particles, (.+) of memory, about ([\d,]+) steps; expected wall time "
                      r".+ \(.+ on a first run, which compiles the kernels\); nothing written", line)
    assert match, line
    params = scene.parameters()
    params.set("run.n", n)
    actual = scene.build(params).n
    assert abs(int(match.group(1).replace(",", "")) / actual - 1) < 0.05  # lattices: n^d to a few rows


@pytest.mark.parametrize("scene_name", SCENES)
def test_each_scene_estimate_is_the_cost_its_benchmark_measured(scene_name):
    """tisph/scenes/costs.json (benchmarks/bench_costs.py) holds every scene's default runs; at the scene's
    defaults the estimate gives back their particle counts and wall times, and it scales the
    steps with n."""

    from tisph.numerics.formulations import COMPARE
    from tisph.scenes import size as _size

    scene = scene_declaration(scene_name)
    params = scene.parameters()
    warm = cold = 0.0
    for formulation in COMPARE:
        cost = _size.cost_entry(scene_name, formulation)["cost"]
        size = _size.estimate(scene, params, [formulation])
        assert size.steps == cost["steps"] and size.numerics_as_measured
        assert size.particles == cost["particles"]
        assert size.seconds == pytest.approx(cost["wall_seconds_warm"], rel=0.02)
        # a cold run measured faster than the warm one (noise) counts as no compilation cost
        cold_wall = max(cost["wall_seconds_cold"], cost["wall_seconds_warm"])
        assert size.seconds + size.compile_seconds == pytest.approx(cold_wall, rel=0.02)
        warm += cost["wall_seconds_warm"]
        cold += cold_wall
    both = _size.estimate(scene, params, list(COMPARE))
    assert both.seconds == pytest.approx(warm, rel=0.02)
    assert both.seconds + both.compile_seconds == pytest.approx(cold, rel=0.02)
    finer = scene.parameters()
    finer.set("run.n", 2 * params["run.n"])
    energy = _size.cost_entry(scene_name, "energy")["cost"]
    assert _size.estimate(scene, finer, ["energy"]).steps == pytest.approx(2 * energy["steps"], abs=1)
    other = scene.parameters()
    other.set("sph.eta", params["sph.eta"] * 1.1)
    assert not _size.estimate(scene, other, ["energy"]).numerics_as_measured


def test_a_run_too_large_for_the_memory_is_refused_before_it_generates_anything(tmp_path, capsys,
                                                                                 monkeypatch):
    from tisph.scenes import kh
    from tisph.scenes import size as _size

    built = []
    build = kh.SCENE.build
    monkeypatch.setattr(kh.SCENE, "build", lambda params: built.append(params["run.n"]) or build(params))
    out = tmp_path / "huge"
    assert main(kh.SCENE, ["--n", "20000", "--out", str(out)]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert re.match(r"error: --n 20000: about [\d,]+ particles need about [\d.]+ GiB of memory, "
                    r"but .* is available$", err), err
    assert not out.exists()
    assert built and max(built) <= _size.PROBE_N  # sized from a probe, never generated at n = 20000
    assert main(kh.SCENE, ["--n", "20000", "--dry-run", "--out", str(out)]) == EXIT_BAD_INPUT  # not "fits"
    assert "GiB of memory, but" in capsys.readouterr().err and not out.exists()


def test_a_wall_clock_limit_stops_the_run_at_a_step_boundary_with_a_final_snapshot(tmp_path, monkeypatch):
    """The limit is read off the clock the command line and the runner share; a fake clock that
    advances 0.05 s at every reading makes the test independent of the machine's load."""
    import time as real_time
    from types import SimpleNamespace

    from tisph.apps import _execute
    from tisph.run import runner as runner_module
    from tisph.scenes import kh

    readings = iter(1000.0 + 0.05 * k for k in range(1, 10**9))
    fake = SimpleNamespace(**{name: getattr(real_time, name) for name in dir(real_time)
                              if not name.startswith("_")})
    fake.perf_counter = lambda: next(readings)
    monkeypatch.setattr(_execute, "time", fake)
    monkeypatch.setattr(runner_module, "time", fake)
    argv = ["--n", "48", "--t-end", "2", "--no-frames", "--quiet", "--max-wall", "1", "--out", str(tmp_path)]
    assert main(kh.SCENE, argv) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"].startswith("stopped at the wall-clock limit run.max_wall_seconds = 1 (t = ")
    assert 0.0 < summary["t_end"] < 2.0 and 1 <= summary["steps"] < 20  # 20 readings of 0.05 s
    snapshots = sorted((tmp_path / "snapshots").glob("snapshot_*.hdf5"))
    assert snapshots, "no final snapshot"
    from tisph.output import io

    assert io.load(snapshots[-1]).state.time == summary["t_end"]


def test_progress_eta_leaves_out_the_first_step_and_reports_the_last_dt(monkeypatch):
    import io as text_io
    from types import SimpleNamespace

    from tisph.apps import _progress

    clock = iter([0.0, 10.0, 11.0, 12.0])  # start; step 1 ends after 10 s of compilation
    monkeypatch.setattr(_progress.time, "perf_counter", lambda: next(clock))
    stream = text_io.StringIO()  # not a terminal: plain lines
    progress = _progress.ProgressObserver("kh", 1.0, 0.0, stream=stream)
    sim = SimpleNamespace(time=0.0, n=1000, stats=SimpleNamespace(steps=0))
    run = SimpleNamespace(sim=sim, last_dt=0.0, restart_steps=0)
    runner = SimpleNamespace(runs=[run], time=0.0)
    progress.started(runner)
    for t, steps, dt in ((0.01, 1, 0.01), (0.51, 51, 0.01)):
        sim.time, sim.stats.steps, run.last_dt = t, steps, dt
        progress.stepped(runner)
    sim.time, sim.stats.steps, run.last_dt = 1.0, 100, 0.0049  # the last step, shortened to t_end
    progress.finished(runner)
    first, middle, last = stream.getvalue().splitlines()
    assert "ETA ?" in first and "? particle-steps/s" in first
    # 0.49 left at 0.5 per second since step 1 (the whole run's rate would say 10.6 s); 50 steps
    # of 1000 particles in 1 s
    assert "ETA 1.0 s" in middle and "5e+04 particle-steps/s" in middle
    assert "dt 4.900e-03" in last and "ETA 0.0 s" in last  # the last real dt, never dt 0


def test_a_run_repeats_from_its_own_config_file_bit_for_bit_and_the_file_says_where_values_came_from(
        tmp_path):
    from tisph.scenes import blob

    first, second = tmp_path / "first", tmp_path / "second"
    argv = ["--n", "12", "--set", "sph.eta=1.3", "--set", "blob.t_end_tau=0.2", "--no-frames", "--quiet"]
    assert main(blob.SCENE, argv + ["--out", str(first)]) == 0
    config = first / "config.toml"
    with open(config, "rb") as fh:
        tables = tomllib.load(fh)
    sources = tables["sources"]
    assert (sources["sph.eta"] == "--set" and sources["run.n"] == "--n"
            and sources["run.frames"] == "--no-frames")
    assert sources["sph.kernel"] == "scene" and sources["sph.h_max_iter"] == "default"
    assert sources["run.t_end"] == "scene"  # blob derives it from blob.t_end_tau
    assert tables["sph"]["eta"] == 1.3 and tables["run"]["n"] == 12
    assert main(blob.SCENE, ["--config", str(config), "--quiet", "--out", str(second)]) == 0
    a, b = (json.loads((d / "summary.json").read_text()) for d in (first, second))
    assert a["errors"] == b["errors"] and a["steps"] == b["steps"] and a["t_end"] == b["t_end"]
    with open(second / "config.toml", "rb") as fh:
        again = tomllib.load(fh)
    assert ({k: v for k, v in again.items() if k != "sources"}
            == {k: v for k, v in tables.items() if k != "sources"})
    assert again["sources"]["sph.eta"] == f"config {config}"


@pytest.mark.parametrize("text, message", [
    (None, "cannot read config file"),
    ("[sph\n", "is not valid TOML"),
    ("[sph]\nnope = 1\n", "unknown parameter 'sph.nope'"),
    ('[sph]\neta = "big"\n', "invalid value for sph.eta"),
])
def test_a_bad_config_file_is_a_one_line_error(text, message, tmp_path, capsys):
    path = tmp_path / "config.toml"
    if text is not None:
        path.write_text(text)
    code, _, stderr = run_main(sod, ["--config", str(path), "--out", str(tmp_path / "never")], capsys)
    assert code == EXIT_BAD_INPUT
    assert len(stderr.strip().splitlines()) == 1 and message in stderr
    assert not (tmp_path / "never").exists()


@pytest.mark.parametrize("setting, message", [
    ("sph.cfl=1.5", "sph.cfl must be <= 1, got 1.5"),
    ("sph.eta=0", "sph.eta must be > 0, got 0.0"),
    ("sph.beta=-2", "sph.beta must be >= 0, got -2.0"),
    ("run.resolution=8", "run.resolution must be >= 16, got 8"),
])
def test_declared_ranges_are_enforced_and_shown_in_the_help(setting, message, tmp_path, capsys):
    code, _, stderr = run_main(sod, ["--set", setting, "--out", str(tmp_path / "never")], capsys)
    assert code == EXIT_BAD_INPUT and stderr.strip() == f"error: {message}"
    key = setting.split("=")[0]
    bound = message.split(" must be ")[1].split(",")[0]
    assert bound in sod.SCENE.parameters().describe(key).rsplit("[", 1)[1]


@pytest.mark.parametrize("scene_name, setting, message", [
    # common keys whose default a scene overrides keep their declared range
    ("kh", "run.output_dt=0", "run.output_dt must be > 0, got 0.0"),
    ("kh", "run.output_dt=-0.1", "run.output_dt must be > 0, got -0.1"),
    ("kh", "run.fps=0", "run.fps must be > 0, got 0"),
    ("kh", "sph.eta=0", "sph.eta must be > 0, got 0.0"),
    ("sod", "run.max_projected_steps=-1", "run.max_projected_steps must be >= 1, got -1"),
    ("sod", "run.progress_seconds=-1", "run.progress_seconds must be >= 0, got -1.0"),
    ("sod", "sph.h_tol=inf", "sph.h_tol must be a finite number, got inf"),
    ("sod", "sph.acc_cfl=inf", "sph.acc_cfl must be a finite number, got inf"),
    ("sod", "sod.v_left=-inf", "sod.v_left must be a finite number, got -inf"),
    ("blob", "blob.output_dt_tau=0", "blob.output_dt_tau must be > 0, got 0.0"),
])
def test_every_scene_keeps_the_declared_ranges_of_what_it_overrides(scene_name, setting, message, tmp_path,
                                                                    capsys):
    import importlib

    scene = importlib.import_module(f"tisph.scenes.{scene_name}")
    code, _, stderr = run_main(scene, ["--set", setting, "--out", str(tmp_path / "never")], capsys)
    assert code == EXIT_BAD_INPUT and stderr.strip() == f"error: {message}"
    assert not (tmp_path / "never").exists()


@pytest.mark.parametrize("scene_name", SCENES)
def test_every_numeric_parameter_declares_its_range(scene_name):
    params = scene_declaration(scene_name).parameters()
    missing = [key for key, declared in params._declared.items()
               if declared.numeric and not declared.has_range]
    assert missing == []


def test_help_version_and_errors_print_nothing_but_their_own_text(tmp_path):
    env = {k: v for k, v in __import__("os").environ.items() if k != "ENABLE_TAICHI_HEADER_PRINT"}
    runs = {
        "--version": subprocess.run([sys.executable, "-m", "tisph.apps.kh", "--version"],
                                    capture_output=True, text=True, timeout=120, env=env),
        "--help": subprocess.run([sys.executable, "-m", "tisph.apps.kh", "--help"],
                                 capture_output=True, text=True, timeout=120, env=env),
        "error": subprocess.run([sys.executable, "-m", "tisph.apps.kh", "--n", "-1",
                                 "--out", str(tmp_path / "x")],
                                capture_output=True, text=True, timeout=120, env=env),
    }
    assert runs["--version"].stdout.strip() == "tisph 0.2.0"
    citation = (Path(__file__).resolve().parent.parent / "CITATION.cff").read_text()
    assert "\nversion: 0.2.0\n" in citation  # the citation names the version tisph reports
    assert runs["--help"].stdout.startswith("usage: python -m tisph.apps.kh")
    assert (runs["error"].stdout == ""
            and runs["error"].stderr.strip() == "error: --n must be >= 1, got -1")
    for proc in runs.values():
        assert "[Taichi]" not in proc.stdout + proc.stderr


def test_every_sph_parameter_defaults_to_the_library_default():
    """The command line's sph.* defaults (tisph/scenes/base.py) and SimConfig's field defaults are one fact
    written twice: the library runs the same numerics without the app layer."""
    import dataclasses

    from tisph.numerics.simulation import SimConfig
    from tisph.scenes.base import SPH_PARAMETERS

    library = {f.name: f.default for f in dataclasses.fields(SimConfig)}
    for key, param in SPH_PARAMETERS.items():
        name = key.split(".", 1)[1]
        assert name in library, key
        assert param.default == library[name], (key, param.default, library[name])


@pytest.mark.parametrize("argv, warned", [
    (["--set", "sph.conductivity_signal=velocity"],
     "sph.conductivity_signal = velocity has no effect without sph.conductivity > 0"),
    (["--set", "sph.h_phase_max=10"], "sph.h_phase_max = 10.0 has no effect without sph.h_from = phase"),
    (["--set", "sph.conductivity=0.1", "--set", "sph.conductivity_signal=velocity"], None),
    (["--set", "sph.alpha_switch=true", "--set", "sph.alpha_min=0.2"], None),
])
def test_a_dependent_parameter_set_where_it_has_no_effect_is_logged(argv, warned, caplog):
    with caplog.at_level(logging.WARNING, logger="tisph.scenes.base"):
        params, _ = parse(sod.SCENE, argv + ["--out", "never"])
    messages = [r.getMessage() for r in caplog.records if r.name == "tisph.scenes.base"]
    assert messages == ([warned] if warned else [])


def test_a_config_file_of_a_run_replays_without_warnings(tmp_path, caplog):
    """config.toml holds every parameter, the defaults of inactive ones too: a replay warns only
    of values the user changed."""
    params, _ = parse(sod.SCENE, ["--out", "never"])
    config = tmp_path / "config.toml"
    config.write_text(params.to_toml())
    with caplog.at_level(logging.WARNING, logger="tisph.scenes.base"):
        replayed, _ = parse(sod.SCENE, ["--config", str(config), "--out", "never"])
        assert dict(replayed) == dict(params)
        assert not [r for r in caplog.records if r.name == "tisph.scenes.base"]
        config.write_text(params.to_toml().replace("alpha_min = 0.1", "alpha_min = 0.3"))
        parse(sod.SCENE, ["--config", str(config), "--out", "never"])
    messages = [r.getMessage() for r in caplog.records if r.name == "tisph.scenes.base"]
    assert messages == ["sph.alpha_min = 0.3 has no effect without sph.alpha_switch = true"]


def test_a_relaxed_start_says_so_on_the_terminal_unless_quiet(tmp_path, capsys):
    from tisph.scenes import contact

    argv = ["--n", "40", "--max-steps", "1", "--no-frames", "--set", "contact.start=relaxed",
            "--set", "contact.relax_cycles=2"]
    assert main(contact.SCENE, argv + ["--out", str(tmp_path / "a")]) == 0
    out = capsys.readouterr().out
    assert "contact [energy]: relaxing the start to the formulation's own uniform-pressure equilibrium " \
           "(2 cycles of 4 steps) ..." in out
    assert main(contact.SCENE, argv + ["--quiet", "--out", str(tmp_path / "b")]) == 0
    assert capsys.readouterr().out == ""

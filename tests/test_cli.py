"""The command line's demonstration job and benchmark run and write what they say."""

import json
import os
import re

import numpy as np
import pytest

from mtg_envs.cli import main


def test_demo_writes_costs_and_frames(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path), "--presets", "I", "--no-gait"]) == 0
    out = capsys.readouterr().out
    assert "PendulumMTG-v1" in out and "cost_activation" in out
    results = json.loads((tmp_path / "demo.json").read_text())
    assert set(results) == {"PendulumTorque-v1/I", "PendulumMTG-v1/I"}
    for res in results.values():
        assert abs(res["q_final"] - (-20 * 3.14159265 / 180)) < 0.05  # the controller arrives
    for name in ("PendulumTorque-v1_sim-I.png", "PendulumMTG-v1_sim-I.png"):
        assert (tmp_path / name).stat().st_size > 1000


def test_bench_prints_ratios(capsys, subject01):
    from mtg_envs.jobs.bench import run_benchmark

    figures = run_benchmark(env_ids=("Walker2d-v5", "mtg_envs/PendulumMTG-v1"), seconds=0.05,
                            rounds=1, progress=False, vector_envs=2, ppo_steps=64)
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert json.loads(line) == json.loads(json.dumps(figures))
    assert figures["ratio_to_reference"]["Walker2d-v5"] == 1.0
    assert figures["mtg_call_us"]["native"] > 0 and figures["raw_mj_step_per_second_hat2d"] > 0
    assert "mtg_envs/PendulumMTG-v1 (Python MTG, compiled)" in figures["steps_per_second"]
    assert figures["vector_ratio_to_reference"]["Walker2d-v5 x2 sync"] == 1.0
    assert figures["vector_reference"]["mtg_envs/PendulumMTG-v1 x2 batch"] == \
        "mtg_envs/PendulumMTG-v1 x2 sync"  # like with like, not against Walker2d
    assert set(figures["vector_steps_per_second"]) == {
        "Walker2d-v5 x2 sync", "mtg_envs/GaitTrackMTG-v1 x2 batch",
        "mtg_envs/GaitTrackTorque-v1 x2 batch", "mtg_envs/PendulumMTG-v1 x2 batch",
        "mtg_envs/PendulumMTG-v1 x2 sync"}
    for run in figures["ppo"].values():
        assert run["timesteps"] >= 64 and 0 < run["rollout_share"] < 1
    split = figures["step_time_split_us"]["Walker2d-v5"]
    assert 0 < split["mujoco_us"] < split["step_us"]


def test_time_split_counts_mujoco_time_and_restores_mujoco():
    import mujoco

    from mtg_envs.jobs.bench import time_split

    step = mujoco.mj_step
    t = time_split("mtg_envs/PendulumTorque-v1", steps=200)
    assert mujoco.mj_step is step  # the timing wrappers are gone
    assert 0 < t["mujoco_us"] < t["step_us"]  # MuJoCo's share is a part of the step


def test_render_writes_gifs(tmp_path, subject01):
    from mtg_envs.jobs.render import render_reference, render_rollout

    from PIL import Image

    n = render_reference(str(tmp_path / "ref.gif"), width=64, height=48)
    assert n > 3 and (tmp_path / "ref.gif").stat().st_size > 1000
    # real time: 8 ms env steps, every 5th drawn, 40 ms per frame (the GIF's unit is 10 ms)
    assert Image.open(tmp_path / "ref.gif").info["duration"] == 40
    res = render_rollout(str(tmp_path / "roll.gif"), "mtg_envs/GaitTrackMTG-v1", policy="zero",
                         steps=10, width=64, height=48)
    assert 1 <= res["steps"] <= 10 and (tmp_path / "roll.gif").exists()


def test_frame_stride_gives_whole_10_ms_frames():
    from mtg_envs.jobs.render import frame_stride

    assert frame_stride(0.008) == 5 and frame_stride(0.01) == 2 and frame_stride(0.002) == 10


def test_gait_id_report(tmp_path, capsys, subject01):
    assert main(["gait-id", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "knee_angle_r" in out and "RMSE" in out
    result = json.loads((tmp_path / "gait_id.json").read_text())
    assert result["rmse"]["lumbar_extension"] < 0.5
    assert (tmp_path / "gait_id.png").stat().st_size > 10000


def test_gait_id_without_an_id_file_reports_our_residuals(tmp_path, capsys, subject01):
    """A trial given without its ID file: our ID's pelvis residuals instead of a comparison
    (subject01's files, the ID file left out: the residuals are small, as the GRF explain
    the motion)."""
    args = [subject01[n] for n in ("subject01_walk_IK.mot", "subject01_walk_grf.mot",
                                   "subject01_walk_grf.xml")]
    assert main(["gait-id", "--trial", *args, "--out", str(tmp_path)]) == 0
    assert "no ID file" in capsys.readouterr().out
    result = json.loads((tmp_path / "gait_id.json").read_text())
    assert "rmse" not in result and result["torque_source"].startswith("mtg_envs inverse")
    assert set(result["residuals"]) == {"pelvis_tx", "pelvis_ty", "pelvis_tilt"}
    assert result["residuals"]["pelvis_ty"]["rms"] < 100.0  # N, about 14 % of body weight
    assert result["torques"]["knee_angle_r"]["max_abs"] > 20.0


def test_data_fetch_with_setting_verifies_local_folder(subject01, capsys):
    assert main(["data", "fetch"]) == 0
    assert "checksums ok" in capsys.readouterr().out


def test_missing_data_is_a_clear_error(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("MTG_ENVS_DATA", str(tmp_path / "missing"))
    assert main(["gait-id", "--out", str(tmp_path)]) == 2
    assert "is not a folder" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    ["bench", "--seconds", "0.1", "--rounds", "1"],
    ["render"],
    ["train", "gait-td-ppo"],
    ["evaluate", "baselines/policies/gait-td-warm-ppo"],
    ["evaluate", "baselines/policies/run-td-dagger-ppo"],
])
def test_commands_that_need_data_say_so_before_any_work(tmp_path, monkeypatch, capsys, argv):
    """Without the data, one line naming the missing file and how to get it, before a
    benchmark, a rollout or a training starts (they used to fail after 11-19 s)."""
    empty = tmp_path / "data" / "opensim-gait10dof18musc"
    empty.mkdir(parents=True)
    monkeypatch.setenv("MTG_ENVS_DATA", str(empty))
    root = os.path.dirname(os.path.dirname(__file__))
    argv = [os.path.join(root, a) if a.startswith("baselines/") else a for a in argv]
    out = [] if argv[0] == "bench" else ["--out", str(tmp_path / "out")]
    assert main(argv + out) == 2
    err = capsys.readouterr().err
    assert err.startswith("mtg-envs: ") and "is not in" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_reproduce_quick(tmp_path, subject01, capsys):
    assert main(["reproduce", "--quick", "--out", str(tmp_path)]) == 0
    res = json.loads((tmp_path / "results.json").read_text())
    assert res["settings"]["quick"] and res["chosen_cost_function"] == "B"
    for key, study in {**res["pendulum"], **res["tracking"]}.items():
        assert study["success"], (key, study["status"])
    assert set(res["tracking"]["TD"]["q_rmse_deg"]) == {
        "lumbar_extension", "hip_flexion_r", "hip_flexion_l", "knee_angle_r", "knee_angle_l",
        "ankle_angle_r", "ankle_angle_l"}
    tables = (tmp_path / "tables.md").read_text()
    assert "Table 11" in tables and "| TD, thesis | 0.41 |" in tables
    for fig in ("fig17_pendulum_I.png", "fig19_pendulum_III.png", "fig21_tracking.png",
                "fig22_mtg_pairs.png"):
        assert (tmp_path / fig).stat().st_size > 10000
    report = (tmp_path / "report.md").read_text()
    assert "fig21_tracking.png" in report and "## Targets" in report
    assert "True" not in report and "False" not in report  # no Python reprs
    assert "thesis' window, the first 80 %" in report
    assert "[1/" in capsys.readouterr().out  # progress lines
    # regression on the thesis' window (one interval per frame, trapezoidal, cost B)
    td, mtg = res["tracking"]["TD"], res["tracking"]["MTG/B"]
    assert td["mean_q_rmse_deg"] == pytest.approx(0.3071, abs=0.01)
    assert td["mean_tau_rmse_Nm"] == pytest.approx(2.1000, abs=0.02)
    assert mtg["mean_q_rmse_deg"] == pytest.approx(3.6756, abs=0.01)
    assert mtg["mean_tau_rmse_Nm"] == pytest.approx(4.7416, abs=0.02)
    assert abs(td["iterations"] - 9) <= 2 and abs(mtg["iterations"] - 119) <= 18
    # --quick reports the full run's pendulum optimum (the same settings)
    assert res["pendulum"]["I/MTG"]["cost"] == pytest.approx(0.0572, abs=5e-4)


def test_jobs_degrade_without_matplotlib(tmp_path, monkeypatch, capsys):
    """Installed without the plot extra, the demo writes its numbers and says what it
    skipped instead of dying after the work."""
    import builtins

    real_import = builtins.__import__

    def no_matplotlib(name, *args, **kwargs):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError("No module named 'matplotlib'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    assert main(["demo", "--out", str(tmp_path), "--presets", "I", "--no-gait"]) == 0
    out = capsys.readouterr().out
    assert "skipped: matplotlib is not installed" in out
    assert (tmp_path / "demo.json").exists() and not list(tmp_path.glob("*.png"))


@pytest.mark.parametrize("argv, message", [
    (["convert-osim", "/no/such/model.osim"], "no such .osim file"),
    (["render", "--env", "mtg_envs/NoSuch-v0"], "unknown --env"),
    (["render", "--policy", "/no/such/policy"], "no config.toml"),
    (["render", "--steps", "-1"], "--steps must be positive"),
    (["reproduce", "--fraction", "2"], "--fraction must be in"),
    (["reproduce", "--intervals", "0"], "--intervals must be at least 20"),
    (["reproduce", "--intervals", "1"], "--intervals must be at least 20"),
    (["bench", "--rounds", "0"], "--rounds must be a positive integer"),
    (["evaluate", "/no/such/run"], "no config.toml"),
    (["fit-mtg", "--split", "right-leg"], "unknown --split 'right-leg'"),
    (["fit-mtg", "--a-max", "0"], "--a-max must be in (0, 1]"),
    (["predict-gait", "--model", "MTG-fitted"], "needs --fitted-table"),
    (["predict-gait", "--model", "Hill"], "unknown --model 'Hill'"),
    (["predict-gait", "--duration", "0.7", "0.5"], "contradict each other"),
    (["predict-gait", "--speed", "7"], "outside walking's"),
    (["predict-gait", "--starts", "td"], "--starts: the start 'td' (from the TD prediction) "
                                         "is for the MTG models"),
    (["predict-gait", "--model", "MTG", "--starts", "random"], "unknown start 'random'"),
    (["track-contact", "--models", "TD", "MTG-fitted"], "needs --fitted-table"),
    (["control-gait", "--model", "MTG-fitted"], "needs --fitted-table"),
    (["control-gait", "--model", "PD"], "unknown --model 'PD'"),
    (["control-gait", "--motion", "hopping"], "unknown --motion 'hopping'; known: walking, running"),
    (["control-gait", "--model", "MTG", "--initial-activation", "half"],
     "unknown --initial-activation 'half'; known: zero, reference"),
    (["control-gait", "--initial-activation", "reference"], "is for the MTG models"),
    (["control-gait", "--model", "MTG", "--excitation-margin", "0.5"],
     "--excitation-margin must be in [0, 0.5), got 0.5"),
    (["control-gait", "--excitation-margin", "0.1"], "is for the MTG models (TD has no excitations)"),
    (["gait-id", "--trial", "ik.mot", "grf.mot"], "--trial takes 3 or 4 files"),
    (["fit-mtg", "--trial", "ik.mot"], "--trial takes 3 or 4 files"),
    (["fit-mtg", "--trial", "/no/ik.mot", "/no/grf.mot", "/no/loads.xml"], "no such file"),
    (["control-gait", "--episodes", "0"], "--episodes must be at least 1"),
    (["control-gait", "--model", "MTG", "--ocp-weights", "1", "0.1", "0"],
     "--ocp-weights takes 4 non-negative weights for MTG, got 1 0.1 0"),
    (["control-gait", "--ocp-weights", "1", "-0.1", "0"], "takes 3 non-negative weights for TD"),
    (["control-gait", "--model", "MTG-fitted", "--fitted-table", "/no/table.json"],
     "no such file"),
])
def test_user_errors_are_one_line_before_any_work(argv, message, capsys, tmp_path):
    assert main(argv + (["--out", str(tmp_path)] if argv[0] in ("render", "reproduce", "fit-mtg",
                                                       "predict-gait", "track-contact",
                                                       "control-gait")
                       else [])) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mtg-envs: ") and message in err[0]
    assert not any(tmp_path.iterdir())  # nothing written


def test_a_cycle_the_model_cannot_follow_is_one_line(subject01, tmp_path, capsys, monkeypatch):
    """control-gait whose tracking OCP fails (the fitted MTGs on running: infeasible with
    the excitation bounds, measured) says so in one line, not a traceback."""
    import mtg_envs.jobs.control_gait as job
    from mtg_envs.control import NominalCycleError

    def fails(*args, **kwargs):
        raise NominalCycleError("the periodic contact-tracking OCP of mtg_envs/GaitTrackMTG-v1's "
                                "cycle failed (Infeasible_Problem_Detected): no nominal cycle")
    monkeypatch.setattr(job, "run_control_gait", fails)
    assert main(["control-gait", "--model", "MTG", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mtg-envs: the periodic contact-tracking OCP")
    assert "Infeasible_Problem_Detected" in err[0] and "capacity" in err[0]


def test_a_malformed_osim_is_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.osim"
    bad.write_text("<OpenSimDocument><Model")
    assert main(["convert-osim", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.osim" in err[0] and "not valid XML" in err[0]


def test_help_imports_no_scientific_stack():
    """``--help`` of every verb stays fast: argument parsing loads neither scipy, CasADi,
    MuJoCo's envs nor torch (the jobs import what they need when they run)."""
    import subprocess
    import sys

    code = ("import sys\nfrom mtg_envs.cli import COMMANDS, main\n"
            "for verb in COMMANDS:\n"
            "    try:\n        main([verb, '--help'])\n    except SystemExit:\n        pass\n"
            "print(sorted(m for m in ('scipy', 'casadi', 'torch', 'stable_baselines3') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip().splitlines()[-1]
    assert out == "[]"


def _damaged_copy(tmp_path, what):
    """A copy of the committed pendulum policy with one thing wrong."""
    import shutil

    src = os.path.join(os.path.dirname(os.path.dirname(__file__)), "baselines", "policies",
                       "pendulum-td-goal-ppo")
    run = tmp_path / what
    shutil.copytree(src, run)
    if what == "truncated-model":
        data = (run / "model.zip").read_bytes()
        (run / "model.zip").write_bytes(data[:len(data) // 3])
    elif what == "broken-run-json":
        (run / "run.json").write_text("{")
    elif what == "no-statistics":
        (run / "vecnormalize.pkl").unlink()
    elif what == "random-statistics":
        # bytes that pickle quotes in its error, a newline among them (os.urandom's did
        # so by chance and broke the line once)
        junk = b"F\x0cW\xa9W\x02)\x17\n" + np.random.default_rng(0).bytes(2000)  # FLOAT
        (run / "vecnormalize.pkl").write_bytes(junk)
    elif what == "other-env":  # the config edited to another env: actions would broadcast
        cfg = (run / "config.toml").read_text()
        (run / "config.toml").write_text(cfg.replace('mtg_envs/PendulumTorque-v1',
                                                     'mtg_envs/PendulumMTG-v1'))
    return str(run)


@pytest.mark.parametrize("what, message", [
    ("truncated-model", "could not be loaded as a PPO model"),
    ("broken-run-json", "run.json is not valid JSON"),
    ("no-statistics", "no vecnormalize.pkl, but the configuration normalises"),
    ("random-statistics", "could not be loaded as VecNormalize statistics"),
    ("other-env", r"action space \(2,\) of mtg_envs/PendulumMTG-v1"),
])
def test_a_damaged_run_folder_is_one_line_before_any_episode(tmp_path, capsys, what, message):
    run = _damaged_copy(tmp_path, what)
    for argv in (["evaluate", run, "--out", str(tmp_path / "ev")],
                 ["render", "--policy", run, "--out", str(tmp_path / "r")],
                 ["export-policy", run, str(tmp_path / "exported")]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith("mtg-envs: ") and len(err.strip().splitlines()) == 1, err
        assert re.search(message, err), err


def test_demo_frame_titles_fit_the_figure(tmp_path):
    """The title of a 480-px frame ("...endulumMTG-v0 ... q = -68.83 de" was clipped on
    both sides): every line of the drawn title lies inside the saved figure."""
    import numpy as np

    from mtg_envs.jobs.demo import _save_png

    title = ("PendulumMTG-v1, simulation III (-70 -> +70 deg): final frame, t = 1.00 s, "
             "q = -68.83 deg")
    fig = _save_png(str(tmp_path / "f.png"), np.zeros((480, 480, 3), np.uint8), title)
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    renderer = FigureCanvasAgg(fig).get_renderer()  # the figure was closed after saving
    [text] = fig.texts
    box = text.get_window_extent(renderer)
    w, h = fig.get_size_inches() * fig.dpi
    assert 4 <= box.x0 and box.x1 <= w - 4 and 0 <= box.y0 and box.y1 <= h, (box, w, h)
    assert text.get_text().replace("\n", " ") == title


def _ik_variant(subject01, tmp_path, kind):
    lines = open(subject01["subject01_walk_IK.mot"]).read().splitlines()
    end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
    if kind == "1e300":
        cells = lines[end + 12].split("\t")
        cells[3] = "1e300"
        lines[end + 12] = "\t".join(cells)
    else:  # a dropped frame
        del lines[end + 20]
    path = tmp_path / f"ik_{kind}.mot"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


@pytest.mark.parametrize("command", ["gait-id", "fit-mtg"])
@pytest.mark.parametrize("kind, message", [("1e300", "1e\\+300 m is not a plausible value"),
                                           ("dropped", "frames are not evenly spaced")])
def test_a_bad_trial_is_one_line_from_the_cli(subject01, tmp_path, capsys, command, kind,
                                              message):
    trial = [_ik_variant(subject01, tmp_path, kind), subject01["subject01_walk_grf.mot"],
             subject01["subject01_walk_grf.xml"], subject01["subject01_walk_ID.sto"]]
    extra = ["--no-track"] if command == "fit-mtg" else []
    assert main([command, "--out", str(tmp_path / "out"), "--trial", *trial, *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith("mtg-envs: ") and len(err.strip().splitlines()) == 1
    assert re.search(message, err), err


@pytest.mark.parametrize("argv, message", [
    (["demo", "--presets", "V"], "unknown --presets 'V'"),
    (["convergence", "--seed", "-1"], "--seed must be >= 0"),
    (["gait-id", "--window", "100", "200"], "window 100.0-200.0 s holds fewer than two"),
])
def test_more_bad_arguments_are_one_line(subject01, tmp_path, capsys, argv, message):
    assert main(argv + ["--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("mtg-envs: ") and message in err and len(err.splitlines()) == 1


def test_export_policy_never_overwrites_a_policy_unasked(tmp_path, capsys):
    import shutil

    root = os.path.dirname(os.path.dirname(__file__))
    src = os.path.join(root, "baselines", "policies", "pendulum-td-goal-ppo")
    dest = tmp_path / "dest"
    shutil.copytree(os.path.join(root, "baselines", "policies", "pendulum-mtg-goal-ppo"), dest)
    before = (dest / "model.zip").read_bytes()
    assert main(["export-policy", src, str(dest)]) == 2
    assert "holds files already" in capsys.readouterr().err
    assert (dest / "model.zip").read_bytes() == before
    assert main(["export-policy", src, str(dest), "--force"]) == 0
    assert (dest / "model.zip").read_bytes() != before


@pytest.mark.parametrize("argv", [
    ["reproduce", "--quick"], ["demo", "--no-gait"], ["convergence"],
    ["evaluate", "baselines/policies/pendulum-td-goal-ppo"],
    ["render", "--policy", "baselines/policies/pendulum-td-goal-ppo"], ["train", "pendulum-td-ppo"],
    ["fit-mtg"], ["gait-id"], ["predict-gait"], ["control-gait"], ["track-contact"]])
def test_an_unwritable_output_folder_is_one_line_before_any_work(tmp_path, capsys, argv,
                                                                 monkeypatch):
    root = os.path.dirname(os.path.dirname(__file__))
    monkeypatch.chdir(root)
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    for out, message in ((blocker, "is a file, not a folder"),
                         (blocker / "sub" / "dir", "is a file, so the folder cannot be made")):
        assert main(argv + ["--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("mtg-envs: --out ") and message in err, err
        assert len(err.splitlines()) == 1
    assert not (blocker.parent / "sub").exists()  # nothing was made


def test_a_read_only_output_folder_is_refused(tmp_path, capsys, monkeypatch):
    import shutil

    root = os.path.dirname(os.path.dirname(__file__))
    src = os.path.join(root, "baselines", "policies", "pendulum-td-goal-ppo")
    locked = tmp_path / "locked"
    locked.mkdir()
    real_access = os.access
    if os.geteuid() == 0:  # root writes through permissions: make the OS answer as for others
        monkeypatch.setattr(os, "access", lambda p, mode: False if os.path.abspath(p) == str(
            locked) else real_access(p, mode))
    else:
        locked.chmod(0o555)
    try:
        assert main(["export-policy", src, str(locked / "dest")]) == 2
        err = capsys.readouterr().err
        assert err.startswith("mtg-envs: DEST ") and "is not writable" in err, err
        assert main(["demo", "--no-gait", "--out", str(locked)]) == 2
        assert "is not writable" in capsys.readouterr().err
    finally:
        locked.chmod(0o755)
    assert not (locked / "dest").exists()
    shutil.rmtree(locked)


def test_an_error_quoting_junk_is_still_one_printable_line():
    from mtg_envs.cli import one_line

    line = one_line("f.pkl could not be loaded ('\x0cW\xa9W\n)\x00,\t end')\n")
    assert "\n" not in line and line.isprintable()
    assert line == "f.pkl could not be loaded (' W\xa9W )\\x00, end')"

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sb3_latent_bonus.cli import build_parser, main


def test_env_demo_writes_frames_and_statistics(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["env-demo", "--out", str(tmp_path / "demo"), "--tasks", "2", "--episodes", "3"]) == 0
    out = capsys.readouterr().out
    assert "random" in out and "scripted" in out
    for name in ("random_policy.png", "scripted_policy.png", "policy_stats.json"):
        assert (tmp_path / "demo" / name).stat().st_size > 0
    stats = json.loads((tmp_path / "demo" / "policy_stats.json").read_text())
    assert stats["random_policy"]["episodes"] == 6


def test_collect_train_inspect_pipeline(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data, enc = tmp_path / "prior", tmp_path / "enc.pt"
    assert main(["collect", "--out", str(data), "--tasks", "2", "--steps", "800", "--jobs", "1"]) == 0
    assert "rewarded" in capsys.readouterr().out
    assert main(["train-encoder", str(data), "--out", str(enc), "--epochs", "2", "--steps-per-epoch", "3"]) == 0
    assert enc.exists() and enc.with_suffix(".loss.png").stat().st_size > 0
    capsys.readouterr()
    assert main(["inspect-encoder", str(enc), str(data), "--new-tasks", "1", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["factors"]) == {*(f"o_{k}" for k in range(7)), "pusher", "goal"}
    assert set(report["factors"]["o_0"]) >= {"sensitivity_share", "r2_within_new_tasks", "r2_shuffled"}
    assert abs(sum(f["sensitivity_share"] for f in report["factors"].values()) - 1.0) < 1e-9
    assert enc.with_suffix(".inspect.png").stat().st_size > 0
    assert "mean_auc" in report["reward"]
    capsys.readouterr()
    args = ["train", "--method", "latent", "--encoder", str(enc), "--steps", "4096", "--out", str(tmp_path / "train")]
    assert main(args) == 0
    assert "final success" in capsys.readouterr().out
    results = json.loads((tmp_path / "train" / "trpo-latent-task1000000-seed0" / "results.json").read_text())
    assert results["n_episodes"] == 40 and results["spec"]["encoder"] == str(enc)  # 8 envs x 512 steps
    run = tmp_path / "train" / "trpo-latent-task1000000-seed0"
    assert main(["diagnose", str(run), "--episodes", "1"]) == 0
    assert "of 1 sampled episodes" in capsys.readouterr().out
    assert (run / "diagnosis.png").stat().st_size > 0 and (run / "diagnosis.json").exists()
    assert main(["diagnose", str(tmp_path / "no-run")]) == 2
    assert "RUN_DIR: no such folder" in capsys.readouterr().err


def test_missing_input_is_one_line_not_a_traceback(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train-encoder", str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sb3-latent-bonus train-encoder: error:") and "Traceback" not in err


def test_train_refuses_a_missing_encoder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train", "--method", "latent", "--encoder", str(tmp_path / "none.pt")]) == 2
    assert "--encoder: no such file" in capsys.readouterr().err
    assert main(["train", "--method", "latent"]) == 2
    assert "needs encoder" in capsys.readouterr().err


def test_bad_flags_exit_2() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "sb3_latent_bonus", "env-demo", "--tasks", "0"], capture_output=True, text=True
    )
    assert out.returncode == 2 and "expected an integer >= 1" in out.stderr
    out = subprocess.run([sys.executable, "-m", "sb3_latent_bonus", "--help"], capture_output=True, text=True)
    assert out.returncode == 0
    for command in ("env-demo", "collect", "train-encoder", "inspect-encoder", "train", "benchmark", "explore", "demo"):
        assert command in out.stdout


def test_closed_stdout_pipe_exits_quietly() -> None:
    # A command whose reader went away (``sb3-latent-bonus ... | head``): exit 141, no traceback.
    code = (
        "import sys; from sb3_latent_bonus import cli\n"
        "def cmd(args): raise BrokenPipeError(32, 'Broken pipe')\n"
        "cli.cmd_env_demo = cmd\n"
        "sys.exit(cli.main(['env-demo']))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert (out.returncode, out.stderr) == (141, "")


def test_every_flag_of_every_subcommand_has_help() -> None:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    missing = [
        f"{name} {action.option_strings or action.dest}"
        for name, parser in sub.choices.items()
        for action in parser._actions
        if not isinstance(action, argparse._HelpAction) and not action.help
    ]
    assert missing == []


def test_inspect_with_named_factors_and_new_task_logs_without_reward(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from sb3_latent_bonus.data import RolloutWriter
    from sb3_latent_bonus.envs.collect import collect_prior_tasks

    data, enc = tmp_path / "prior", tmp_path / "enc.pt"
    collect_prior_tasks(data, [0, 1], 800, n_jobs=1)
    assert main(["train-encoder", str(data), "--out", str(enc), "--epochs", "1", "--steps-per-epoch", "2"]) == 0
    new = RolloutWriter(tmp_path / "new" / "task_9", 9, (18,))  # a new task's rollouts, never rewarded
    new.start_episodes()
    rng = np.random.default_rng(0)
    for _ in range(50):
        new.add(rng.uniform(-0.5, 0.5, (1, 18)), np.zeros(1), np.zeros(1, bool), np.zeros(1, bool))
    new.close()
    capsys.readouterr()
    args = [
        "inspect-encoder",
        str(enc),
        str(data),
        "--factors",
        "o_0=0:2,pusher=14:16",
        "--new-data",
        str(tmp_path / "new"),
    ]
    assert main([*args, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["factors"]) == {"o_0", "pusher"}
    assert report["n_new_tasks"] == 1


def test_train_with_a_preset_runs_exactly_that_presets_run(tmp_path: Path) -> None:
    from dataclasses import asdict

    from sb3_latent_bonus.experiments.benchmark import PRESETS

    args = ["train", "--preset", "paper-ppo", "--method", "oracle", "--task", "2000001", "--seed", "3"]
    assert main([*args, "--steps", "2048", "--out", str(tmp_path)]) == 0
    config = json.loads((tmp_path / "ppo-oracle-task2000001-seed3" / "config.json").read_text())
    expected = asdict(PRESETS["paper-ppo"].run_spec("oracle", 2_000_001, 3))
    expected["total_steps"] = 2048
    assert config == json.loads(json.dumps(expected))
    assert config["success_threshold"] == 0.1 and config["n_envs"] == 8


def test_out_pointing_at_a_file_is_one_line_not_a_traceback(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "file.txt"
    blocker.write_text("mine")
    assert main(["collect", "--out", str(blocker / "prior"), "--tasks", "1", "--steps", "200", "--jobs", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sb3-latent-bonus collect: error:") and "file.txt" in err and "Traceback" not in err
    assert blocker.read_text() == "mine"


def test_collect_never_deletes_a_users_files_and_refuses_other_steps(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    task = tmp_path / "prior" / "task_0"
    task.mkdir(parents=True)
    (task / "notes.txt").write_text("mine")
    assert main(["collect", "--out", str(tmp_path / "prior"), "--tasks", "1", "--steps", "200", "--jobs", "1"]) == 2
    assert "did not write (notes.txt)" in capsys.readouterr().err and (task / "notes.txt").read_text() == "mine"
    (task / "notes.txt").unlink()
    (task / "chunk_00000.npz").write_bytes(b"half")  # what a killed logger leaves: cleared and redone
    assert main(["collect", "--out", str(tmp_path / "prior"), "--tasks", "1", "--steps", "200", "--jobs", "1"]) == 0
    capsys.readouterr()
    assert main(["collect", "--out", str(tmp_path / "prior"), "--tasks", "1", "--steps", "400", "--jobs", "1"]) == 2
    assert "collected for 200 steps, not the 400 asked for" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["train", "benchmark", "explore", "env-demo"])
def test_an_unwritable_out_is_refused_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    blocker = tmp_path / "taken"
    blocker.write_text("mine")
    extra = ["--method", "none"] if command == "train" else []
    assert main([command, *extra, "--out", str(blocker)]) == 2
    assert f"--out: {blocker} is a file; give a folder" in capsys.readouterr().err
    assert blocker.read_text() == "mine"


def test_train_with_a_config_runs_that_config_files_run(tmp_path: Path) -> None:
    from dataclasses import asdict

    from sb3_latent_bonus.experiments.benchmark import config_with

    settings = {"task_set": "validation", "total_steps": 2048, "self_imitation": {"n_updates": 2}, "seeds": 9}
    (tmp_path / "grid.json").write_text(json.dumps(settings))
    args = ["train", "--preset", "paper", "--config", str(tmp_path / "grid.json"), "--method", "oracle", "--seed", "1"]
    assert main([*args, "--out", str(tmp_path)]) == 0
    config = json.loads((tmp_path / "trpo-oracle-task2000000-seed1" / "config.json").read_text())
    expected = asdict(config_with("paper", settings).run_spec("oracle", 2_000_000, 1))
    assert config == json.loads(json.dumps(expected))
    assert config["self_imitation"]["n_updates"] == 2 and config["success_threshold"] == 0.1


def test_train_names_config_for_a_bad_config_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train", "--method", "none", "--config", str(tmp_path / "none.yaml")]) == 2
    assert "--config: no such file" in capsys.readouterr().err
    (tmp_path / "grid.json").write_text(json.dumps({"total_step": 10}))
    assert main(["train", "--method", "none", "--config", str(tmp_path / "grid.json")]) == 2
    assert "--config: unknown benchmark settings ['total_step']" in capsys.readouterr().err

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sb3_latent_bonus.cli import main
from sb3_latent_bonus.experiments.exploration import (
    _summarise,
    explore_policy,
    rollout_trajectories,
    run_exploration,
    train_explorer,
)


def test_pure_explorers_write_trajectories_and_figure(tmp_path: Path) -> None:
    result = run_exploration(tmp_path, 1_000_000, 2048, methods=("oracle", "full"), episodes=3)
    assert set(result["methods"]) == {"oracle", "full"}
    for s in result["methods"].values():
        assert 0.0 <= s["object_moved_fraction"] <= 1.0 and s["mean_pusher_path_length"] > 0
        assert s["n_policies"] == 1 and len(s["policies"]) == 1
    assert (tmp_path / "exploration.png").stat().st_size > 0
    saved = json.loads((tmp_path / "exploration.json").read_text())
    assert saved["episodes"] == 3 and saved["tasks"] == [1_000_000] and saved["seeds"] == [0]


def test_several_tasks_and_seeds_are_one_policy_each_and_their_means(tmp_path: Path) -> None:
    result = run_exploration(tmp_path, [1_000_000, 1_000_001], 1024, methods=("oracle", "full"), episodes=2, seeds=2)
    assert result["tasks"] == [1_000_000, 1_000_001] and result["seeds"] == [0, 1]
    for s in result["methods"].values():
        assert [(p["task_id"], p["seed"]) for p in s["policies"]] == [
            (1_000_000, 0),
            (1_000_000, 1),
            (1_000_001, 0),
            (1_000_001, 1),
        ]
        for key in ("object_moved_fraction", "mean_object_displacement", "mean_pusher_path_length"):
            assert s[key] == pytest.approx(np.mean([p[key] for p in s["policies"]]))
        assert s["policies_moving_object"] == sum(p["object_moved_fraction"] >= 0.5 for p in s["policies"])
    # each policy is the one explore_policy trains alone with its task and seed
    alone = explore_policy("full", 1_000_001, 1024, None, 1, 2)
    assert result["methods"]["full"]["policies"][3]["mean_pusher_path_length"] == alone["mean_pusher_path_length"]
    assert alone["trajectories"]["pusher"].shape == (2, 101, 2) and alone["frames"] is None


def test_summary_counts_episodes_in_which_the_object_moved() -> None:
    still = np.zeros((101, 2))
    pushed = np.linspace([0.0, 0.0], [0.3, 0.4], 101)
    traj = {"object": np.stack([still, pushed, still, pushed]), "pusher": np.stack([pushed] * 4)}
    assert _summarise(traj) == pytest.approx(
        {"object_moved_fraction": 0.5, "mean_object_displacement": 0.25, "mean_pusher_path_length": 0.5}
    )


def test_run_exploration_refuses_bad_arguments(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="seeds must be >= 1"):
        run_exploration(tmp_path, 1_000_000, 1024, seeds=0)
    with pytest.raises(ValueError, match="tasks must name"):
        run_exploration(tmp_path, [], 1024)


def test_trajectories_start_at_the_task_and_move_the_pusher() -> None:
    model = train_explorer("oracle", 1_000_000, 2048)
    traj = rollout_trajectories(model, 1_000_000, episodes=2)
    assert traj["pusher"].shape == (2, 101, 2) and traj["object"].shape == (2, 101, 2)
    from sb3_latent_bonus.envs import sample_task

    np.testing.assert_allclose(traj["object"][:, 0], np.float32([sample_task(1_000_000).objects[0]] * 2))
    assert np.abs(np.diff(traj["pusher"], axis=1)).max() > 0


def test_bad_explorer_arguments(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="needs encoder"):
        train_explorer("latent", 0, 2048)
    with pytest.raises(ValueError, match="method must be"):
        train_explorer("none", 0, 2048)
    assert main(["explore", "--encoder", str(tmp_path / "missing.pt")]) == 2
    assert "--encoder: no such file" in capsys.readouterr().err


def test_explore_can_save_its_episodes_as_an_animation(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from PIL import Image

    args = ["explore", "--steps", "2048", "--episodes", "2", "--out", str(tmp_path), "--gif"]
    assert main(args) == 0
    assert "animation:" in capsys.readouterr().out
    with Image.open(tmp_path / "exploration.gif") as gif:
        assert gif.format == "GIF" and gif.size == (2 * 160, 160) and gif.n_frames > 10  # oracle | full
    assert json.loads((tmp_path / "exploration.json").read_text())["animation"].endswith("exploration.gif")

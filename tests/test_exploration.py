from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sb3_latent_bonus.cli import main
from sb3_latent_bonus.experiments.exploration import rollout_trajectories, run_exploration, train_explorer


def test_pure_explorers_write_trajectories_and_figure(tmp_path: Path) -> None:
    result = run_exploration(tmp_path, 1_000_000, 2048, methods=("oracle", "full"), episodes=3)
    assert set(result["methods"]) == {"oracle", "full"}
    for s in result["methods"].values():
        assert 0.0 <= s["object_moved_fraction"] <= 1.0 and s["mean_pusher_path_length"] > 0
    assert (tmp_path / "exploration.png").stat().st_size > 0
    assert json.loads((tmp_path / "exploration.json").read_text())["episodes"] == 3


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

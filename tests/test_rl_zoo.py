"""The RL Zoo hyperparameter files in examples/rl_zoo train (rl-zoo3 is a test-only dependency)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest
from tests_support import tiny_pusher_encoder

# Not imported here: importing rl_zoo3 replaces gymnasium's TimeLimit for the whole process
# (rl_zoo3.gym_patches), which would change the infos every other test compares.
if importlib.util.find_spec("rl_zoo3") is None:
    pytest.skip("rl-zoo3 is not installed (it is in the test extra)", allow_module_level=True)
yaml = pytest.importorskip("yaml")

ROOT = Path(__file__).resolve().parents[1]
ENV = "sb3_latent_bonus/ObjectPusher-v0"


@pytest.mark.parametrize("algo", ["ppo", "trpo"])
def test_the_rl_zoo_file_names_our_wrapper_and_callback(algo: str) -> None:
    hyperparams = yaml.safe_load((ROOT / "examples" / "rl_zoo" / f"{algo}.yml").read_text().replace("!!float ", ""))
    entry = hyperparams[ENV]
    assert list(entry["vec_env_wrapper"][0]) == ["sb3_latent_bonus.VecLatentEntropyBonus"]
    assert entry["callback"] == ["sb3_latent_bonus.VAERetrainCallback"]
    from sb3_latent_bonus.experiments.benchmark import PRESETS

    preset = PRESETS["paper" if algo == "trpo" else "paper-ppo"].run_spec("latent", 1_000_000, 0, "runs/encoder.pt")
    assert (entry["n_envs"], entry["n_steps"], entry["n_timesteps"]) == (preset.n_envs, preset.n_steps, 163_840)
    wrapper = entry["vec_env_wrapper"][0]["sb3_latent_bonus.VecLatentEntropyBonus"]
    assert (wrapper["beta"], wrapper["success_threshold"]) == (preset.beta, preset.success_threshold)


def test_rl_zoo_trains_ppo_with_the_latent_bonus(tmp_path: Path) -> None:
    encoder = tiny_pusher_encoder(tmp_path)
    conf = tmp_path / "ppo.yml"
    conf.write_text((ROOT / "examples" / "rl_zoo" / "ppo.yml").read_text().replace("runs/encoder.pt", str(encoder)))
    command = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", ENV, "--gym-packages", "sb3_latent_bonus",
        "--conf-file", str(conf), "--eval-freq", "-1", "-n", "1024", "--seed", "0",
        "--hyperparams", "n_envs:2", "--log-folder", str(tmp_path / "logs"),
    ]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "bonus/" in done.stdout and "vae/" in done.stdout  # the wrapper and the callback were there
    assert list((tmp_path / "logs" / "ppo").glob("*/sb3_latent_bonus-ObjectPusher-v0.zip"))

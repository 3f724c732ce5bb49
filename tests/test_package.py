"""The package's layering and public names, checked in fresh processes (a test process has
imported everything already, which hides import-order bugs)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

import sb3_latent_bonus as slb


def _python(code: str, cwd: Path) -> str:
    done = subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_the_core_loads_no_environment_family(tmp_path: Path) -> None:
    code = """
import sys, json
import sb3_latent_bonus
import sb3_latent_bonus.bonus, sb3_latent_bonus.callbacks, sb3_latent_bonus.data, sb3_latent_bonus.density
import sb3_latent_bonus.encoder, sb3_latent_bonus.episodes, sb3_latent_bonus.features, sb3_latent_bonus.schedules
import sb3_latent_bonus.wrappers, sb3_latent_bonus.inspect_encoder
before = sorted(m for m in sys.modules if m == "pymunk" or m.startswith("sb3_latent_bonus.envs"))
import gymnasium as gym
env = gym.make("sb3_latent_bonus/ObjectPusher-v0", task_id=3)
obs, _ = env.reset(seed=0)
zoo = gym.make("sb3_latent_bonus:sb3_latent_bonus/ObjectPusher-v0")
print(json.dumps({"before": before, "after": "pymunk" in sys.modules, "obs": len(obs),
                  "zoo": zoo.spec.max_episode_steps}))
"""
    out = json.loads(_python(code, tmp_path))
    assert out == {"before": [], "after": True, "obs": 18, "zoo": 100}


def test_rl_zoo_form_imports_the_package_first(tmp_path: Path) -> None:
    code = """
import gymnasium as gym
env = gym.make("sb3_latent_bonus:sb3_latent_bonus/ObjectPusher-v0", task_id=1)
print(env.reset(seed=0)[0].shape)
"""
    assert _python(code, tmp_path).strip() == "(18,)"


def test_the_encoder_names_import_from_the_root() -> None:
    from sb3_latent_bonus import MultiHeadRewardNet, PriorTaskDataset, RolloutLogger, train_encoder
    from sb3_latent_bonus.data import PriorTaskDataset as Dataset
    from sb3_latent_bonus.encoder import MultiHeadRewardNet as Net

    assert PriorTaskDataset is Dataset and MultiHeadRewardNet is Net
    assert callable(train_encoder) and RolloutLogger.__module__ == "sb3_latent_bonus.data"
    assert {"MultiHeadRewardNet", "PriorTaskDataset", "RolloutLogger", "train_encoder"} <= set(slb.__all__)
    assert slb.task_split(1, 1).new == (1_000_000,)  # an env-family name, loaded on first use


def test_a_latent_bonus_saved_here_loads_and_trains_in_a_fresh_process(tmp_path: Path) -> None:
    """The bug of issue 9: the 'encoder' feature-map kind was known only after someone imported
    sb3_latent_bonus.encoder."""
    from sb3_contrib import TRPO
    from stable_baselines3.common.env_util import make_vec_env
    from tests_support import tiny_pusher_encoder

    encoder = tiny_pusher_encoder(tmp_path)
    venv = slb.VecLatentEntropyBonus(
        make_vec_env(slb.ENV_ID, n_envs=2, seed=0, env_kwargs={"task_id": 1_000_000}),
        encoder=encoder,
        success_threshold=0.5,
    )
    TRPO("MlpPolicy", venv, n_steps=64, seed=0, device="cpu").learn(256, callback=slb.VAERetrainCallback())
    venv.save_bonus(tmp_path / "m_bonus.pt")
    obs = np.random.default_rng(0).uniform(-0.5, 0.5, (4, 18)).astype(np.float32)
    np.save(tmp_path / "obs.npy", obs)
    expected = venv.bonus_model.bonus(obs).tolist()
    code = """
import json, numpy as np
import sb3_latent_bonus as slb
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
model = slb.BonusModel.load("m_bonus.pt")
bonus = model.bonus(np.load("obs.npy")).tolist()
venv = slb.VecLatentEntropyBonus.load("m_bonus.pt", make_vec_env(slb.ENV_ID, n_envs=2, env_kwargs={"task_id": 1000000}))
start = venv.bonus_model.iteration
PPO("MlpPolicy", venv, n_steps=64, device="cpu").learn(128, callback=slb.VAERetrainCallback())
print(json.dumps({"kind": type(model.feature_map).__name__, "bonus": bonus, "start": start,
                  "end": venv.bonus_model.iteration, "gate": venv.success_gate.to_dict()["threshold"]}))
"""
    out = json.loads(_python(code, tmp_path))
    assert out["kind"] == "EncoderFeatures"
    np.testing.assert_allclose(out["bonus"], expected, rtol=1e-12)
    assert out["start"] == 2 and out["end"] == 3 and out["gate"] == 0.5

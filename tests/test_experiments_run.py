from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

import pytest

from sb3_latent_bonus.data import PriorTaskDataset
from sb3_latent_bonus.encoder import train_encoder
from sb3_latent_bonus.envs.collect import collect_prior_tasks
from sb3_latent_bonus.experiments.methods import get_method
from sb3_latent_bonus.experiments.run import METHODS, RunSpec, make_model, run_one, summarise


@pytest.fixture(scope="module")
def encoder_path(tmp_path_factory: pytest.TempPathFactory) -> str:
    root = tmp_path_factory.mktemp("enc")
    collect_prior_tasks(root / "prior", [0, 1], 600, method="scripted", n_jobs=1)
    net, _ = train_encoder(PriorTaskDataset(root / "prior"), hidden=(16,), epochs=1, steps_per_epoch=3)
    return str(net.save(root / "encoder.pt"))


@pytest.mark.parametrize("algo", ["trpo", "ppo"])
@pytest.mark.parametrize("method", METHODS)
def test_every_method_runs_and_writes_its_folder(tmp_path: Path, method: str, algo: str, encoder_path: str) -> None:
    spec = RunSpec(
        method=method,
        algo=algo,
        total_steps=256,
        n_envs=2,
        n_steps=64,
        encoder=encoder_path if method == "latent" else None,
        window_steps=128,
        algo_kwargs={"batch_size": 64},
    )
    results = run_one(spec, tmp_path / spec.run_id)
    assert results["n_episodes"] == 2  # 128 steps per env: one finished 100-step episode each
    assert set(results) >= {"final_success", "steps_to_first_success", "curve", "seconds"}
    folder = tmp_path / spec.run_id
    assert json.loads((folder / "config.json").read_text())["method"] == method
    assert (folder / "progress.csv").stat().st_size > 0 and (folder / "model.zip").exists()
    assert (folder / "model_bonus.pt").exists() == get_method(method).state_bonus


def test_finished_runs_are_not_run_again(tmp_path: Path) -> None:
    spec = RunSpec(method="none", total_steps=128, n_envs=2, n_steps=64, algo_kwargs={"batch_size": 64})
    first = run_one(spec, tmp_path / "r")
    (tmp_path / "r" / "model.zip").unlink()
    second = run_one(spec, tmp_path / "r")
    assert second == first and not (tmp_path / "r" / "model.zip").exists()
    changed = RunSpec(method="none", total_steps=256, n_envs=2, n_steps=64, algo_kwargs={"batch_size": 64})
    with pytest.raises(ValueError, match="holds a finished run with other settings"):
        run_one(changed, tmp_path / "r")


def test_summarise_by_hand() -> None:
    episodes = [(100, 0.0, False), (200, 1.5, True), (300, 0.0, False), (400, 2.0, True)]
    s = summarise(episodes, total_steps=400, window_steps=200, bins=2)
    assert s["steps_to_first_success"] == 200
    assert s["final_success"] == 0.5 and s["final_return"] == 1.0  # episodes at 300 and 400
    assert s["curve"] == {"steps": [200.0, 400.0], "return": [0.75, 1.0], "success": [0.5, 0.5]}


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"method": "magic"}, "method must be one of"),
        ({"method": "none", "algo": "sac"}, "algo must be one of"),
        ({"method": "latent"}, "needs encoder"),
        ({"method": "none", "total_steps": 10}, "less than one rollout"),
        ({"method": "none", "vec_env": "subproc"}, "vec_env must be one of"),
        ({"method": "none", "bonus_kwargs": {"normalize": "refit"}}, "method 'none' has no state bonus"),
        ({"method": "none", "self_imitation": [4]}, "self_imitation must be a dict"),
        ({"method": "none", "self_imitation": {"n_updates": -1}}, "n_updates must be an int >= 0"),
        ({"method": "none", "self_imitation": {"steps": 4}}, "self_imitation: .*unexpected keyword argument 'steps'"),
        ({"method": "none", "rollout_schedule": 128}, "rollout_schedule must be a dict"),
        ({"method": "none", "rollout_schedule": {"n_steps": 0}}, "n_steps must be an int >= 1"),
        ({"method": "none", "rollout_schedule": {}}, "rollout_schedule: .*missing 1 required"),
        ({"method": "none", "action_std_cap": {"max_std": -1}}, "max_std must be a number > 0"),
        ({"method": "none", "action_std_cap": {"std": 1}}, "action_std_cap: .*unexpected keyword argument 'std'"),
        ({"method": "none", "success_settings": {"settings": {"lr": 1e-3}}}, r"unknown names \['lr'\]"),
        ({"method": "none", "success_settings": {"target_kl": 0.05}}, "success_settings: .*unexpected keyword"),
        ({"method": "none", "gaussian_on_success": {}}, "gaussian_on_success .* needs algo_kwargs with use_sde"),
        (
            {"method": "none", "gaussian_on_success": {"max_observations": 0}, "algo_kwargs": {"use_sde": True}},
            "max_observations must be an int >= 1",
        ),
    ],
)
def test_bad_specs(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        RunSpec(**kwargs)


def test_the_first_successful_episode_is_kept_and_success_is_logged(tmp_path: Path) -> None:
    import numpy as np

    from sb3_latent_bonus.envs import ObjectPusherEnv
    from sb3_latent_bonus.experiments.diagnose import read_progress

    # delta=1 rewards every step (the goal is at most 0.8 from the object): every episode succeeds
    spec = RunSpec(
        method="none", total_steps=256, n_envs=2, n_steps=64, env_kwargs={"delta": 1.0}, algo_kwargs={"batch_size": 64}
    )
    run_one(spec, tmp_path / "r")
    with np.load(tmp_path / "r" / "first_success.npz") as saved:
        obs, step = saved["obs"], int(saved["step"])
    assert obs.shape == (101, 18) and step == 200  # 100 vector steps of 2 envs
    start, _ = ObjectPusherEnv(task_id=spec.task_id, delta=1.0).reset(seed=0)
    np.testing.assert_array_equal(obs[0], start)  # from the reset observation on
    assert not np.array_equal(obs[-1], obs[0])
    progress = read_progress(tmp_path / "r" / "progress.csv")
    assert progress["rollout/reached_rate"][-1] == 1.0


def test_diagnose_writes_a_figure_and_the_policys_success(tmp_path: Path) -> None:
    from sb3_latent_bonus.experiments.diagnose import diagnose_run

    spec = RunSpec(
        method="oracle",
        total_steps=256,
        n_envs=2,
        n_steps=64,
        env_kwargs={"delta": 1.0},
        algo_kwargs={"batch_size": 64},
    )
    run_one(spec, tmp_path / "r")
    result = diagnose_run(tmp_path / "r", episodes=2)
    assert result["sampled_success"] == result["mean_action_success"] == 1.0
    assert result["first_success_step"] == 200 and 0.0 <= result["clipped_action_fraction"] <= 1.0
    assert set(result["last_rollout"]) >= {"train/std", "bonus/on", "rollout/reached_rate"}
    assert (tmp_path / "r" / "diagnosis.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "r" / "diagnosis.json").read_text()) == result
    with pytest.raises(FileNotFoundError, match=r"is .* a finished run folder"):
        diagnose_run(tmp_path / "missing")
    with pytest.raises(ValueError, match="episodes must be >= 1"):
        diagnose_run(tmp_path / "r", episodes=0)


def test_policy_episodes_draw_gsde_noise_per_episode_and_every_sde_sample_freq_steps() -> None:
    import numpy as np
    from gymnasium.wrappers import TimeLimit

    from sb3_latent_bonus.envs import ObjectPusherEnv
    from sb3_latent_bonus.envs.tasks import NEW_TASK_ID_OFFSET
    from sb3_latent_bonus.envs.vector import make_pusher_vec_env
    from sb3_latent_bonus.experiments.diagnose import policy_episodes

    model = make_model("ppo", make_pusher_vec_env(1, seed=0), 64, 0, {"use_sde": True, "sde_sample_freq": 40})
    draws = []
    reset_noise = model.policy.reset_noise

    def counted(n_envs: int = 1) -> None:
        reset_noise(n_envs)
        draws.append(model.policy.action_dist.exploration_mat.detach().clone())

    model.policy.reset_noise = counted  # type: ignore[method-assign]
    env = TimeLimit(ObjectPusherEnv(task_id=NEW_TASK_ID_OFFSET), max_episode_steps=100)
    trajectories, _, _ = policy_episodes(model, env, 2, deterministic=False)
    assert [len(t) for t in trajectories] == [101, 101]
    assert len(draws) == 6  # steps 0, 40 and 80 of each episode
    assert not np.array_equal(draws[0].numpy(), draws[3].numpy())
    policy_episodes(model, env, 1, deterministic=True)
    assert len(draws) == 6  # the mean action draws no noise


def test_record_writes_a_playable_gif_of_the_trained_policy(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from PIL import Image

    from sb3_latent_bonus.cli import main
    from sb3_latent_bonus.experiments.diagnose import record_run

    spec = RunSpec(
        method="none", total_steps=256, n_envs=2, n_steps=64, env_kwargs={"delta": 1.0}, algo_kwargs={"batch_size": 64}
    )
    run_one(spec, tmp_path / "r")
    result = record_run(tmp_path / "r", episodes=2, size=32, deterministic=True)
    assert result["frames"] == 202 and result["reached_goal"] == [True, True]  # delta=1: always rewarded
    with Image.open(tmp_path / "r" / "policy.gif") as gif:
        assert gif.format == "GIF" and gif.size == (32, 32) and gif.n_frames > 1
    assert main(["record", str(tmp_path / "r"), "--out", str(tmp_path / "x.gif"), "--size", "32"]) == 0
    assert "1 of 1 episodes reach the goal" in capsys.readouterr().out and (tmp_path / "x.gif").stat().st_size > 0
    with pytest.raises(ValueError, match=r"out must end in \.gif"):
        record_run(tmp_path / "r", out=tmp_path / "x.mp4")
    assert main(["record", str(tmp_path / "nothing")]) == 2


def test_runs_write_tensorboard_event_files_with_the_bonus_keys(tmp_path: Path) -> None:
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    spec = RunSpec(method="oracle", total_steps=512, n_envs=2, n_steps=128, algo_kwargs={"batch_size": 64})
    run_one(spec, tmp_path / "r")
    events = EventAccumulator(str(tmp_path / "r" / "tb"))
    events.Reload()
    keys = set(events.Tags()["scalars"])
    assert {"bonus/mean", "bonus/on", "vae/loss", "rollout/reached_rate", "train/std"} <= keys
    assert len(events.Scalars("bonus/beta")) == 2  # one per rollout
    run_one(
        RunSpec(method="none", total_steps=256, n_envs=2, n_steps=64, algo_kwargs={"batch_size": 64}),
        tmp_path / "plain",
        tensorboard=False,
    )
    assert not (tmp_path / "plain" / "tb").exists()


@pytest.mark.parametrize("algo", ["trpo", "ppo"])
def test_self_imitation_is_added_to_a_run_and_logged(
    tmp_path: Path, algo: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    from sb3_latent_bonus.callbacks import SelfImitationCallback
    from sb3_latent_bonus.experiments import run as run_module
    from sb3_latent_bonus.experiments.benchmark import BenchmarkConfig
    from sb3_latent_bonus.experiments.diagnose import read_progress

    made: list[SelfImitationCallback] = []

    class Recorded(SelfImitationCallback):
        def __init__(self, **kwargs: object) -> None:
            super().__init__(**kwargs)  # type: ignore[arg-type]
            made.append(self)

    monkeypatch.setitem(run_module._CALLBACK_SETTINGS, "self_imitation", Recorded)

    # delta=1 rewards every step: every episode is kept, whole
    spec = RunSpec(
        method="none",
        algo=algo,
        total_steps=512,
        n_envs=2,
        n_steps=64,
        env_kwargs={"delta": 1.0},
        algo_kwargs={"batch_size": 64},
        self_imitation={"n_updates": 2, "batch_size": 32},
    )
    run_one(spec, tmp_path / "r")
    progress = read_progress(tmp_path / "r" / "progress.csv")
    import numpy as np

    # 4 rollouts of 2 x 64 steps: one 100-step episode per env ended in the second
    np.testing.assert_array_equal(progress["sil/transitions"][1:], [0, 200, 200])
    assert np.isfinite(progress["sil/loss"][-1])  # steps once something was stored
    # with torch's fused Adam, SELF_IMITATION_DEFAULTS, under the spec's own arguments
    sil = made[-1]  # the run's (RunSpec's own check builds one too)
    assert sil.optimizer_kwargs == {"fused": True} and sil.n_updates == 2
    assert sil._optimizer is not None and sil._optimizer.param_groups[0]["fused"]
    # a grid passes it to every run, whatever the method
    config = BenchmarkConfig(self_imitation={"n_updates": 2})
    assert config.run_spec("full", 1_000_000, 0).self_imitation == {"n_updates": 2}


def _rewarded_spec(algo: str, **callbacks: Any) -> RunSpec:
    """Four rollouts of 2 x 64 steps of the oracle with delta=1, which rewards every step: the
    first episodes (100 steps) end in the second rollout; ``callbacks`` are RunSpec fields."""
    return RunSpec(
        method="oracle",
        algo=algo,
        total_steps=512,
        n_envs=2,
        n_steps=64,
        env_kwargs={"delta": 1.0},
        algo_kwargs={"batch_size": 32},
        **callbacks,
    )


@pytest.mark.parametrize("algo", ["trpo", "ppo"])
def test_a_rollout_schedule_is_added_to_a_run_and_logged(tmp_path: Path, algo: str) -> None:
    from sb3_latent_bonus.experiments.benchmark import BenchmarkConfig
    from sb3_latent_bonus.experiments.diagnose import read_progress

    # after the switch the NumPy rollouts of FastTRPO / FastPPO fill 32-step buffers
    spec = _rewarded_spec(algo, rollout_schedule={"n_steps": 32})
    result = run_one(spec, tmp_path / "r")
    progress = read_progress(tmp_path / "r" / "progress.csv")
    import numpy as np

    np.testing.assert_array_equal(progress["rollout/n_steps"], [64, 64, 32, 32, 32, 32])
    np.testing.assert_array_equal(progress["time/total_timesteps"], [128, 256, 320, 384, 448, 512])
    assert result["spec"]["rollout_schedule"] == {"n_steps": 32}
    config = BenchmarkConfig(rollout_schedule={"n_steps": 128})
    assert config.run_spec("full", 1_000_000, 0).rollout_schedule == {"n_steps": 128}


def test_an_action_std_cap_is_added_to_a_run_and_logged(tmp_path: Path) -> None:
    from sb3_latent_bonus.experiments.benchmark import BenchmarkConfig
    from sb3_latent_bonus.experiments.diagnose import read_progress

    spec = RunSpec(
        method="none",
        total_steps=512,
        n_envs=2,
        n_steps=64,
        algo_kwargs={"batch_size": 32, "policy_kwargs": {"log_std_init": 1.0}},
        action_std_cap={"max_std": 0.5},
    )
    run_one(spec, tmp_path / "r")
    progress = read_progress(tmp_path / "r" / "progress.csv")
    import numpy as np

    assert progress["train/std_capped"][0] == pytest.approx(0.5)
    assert np.all(progress["train/std_capped"] <= 0.5 * (1 + 1e-6))
    np.testing.assert_array_equal(progress["train/std_cap_on"], [1, 1, 1, 1])
    config = BenchmarkConfig(action_std_cap={"max_std": 1.0, "n_successes": 1})
    assert config.run_spec("none", 1_000_000, 0).action_std_cap == {"max_std": 1.0, "n_successes": 1}


def test_the_entropy_settings_reach_only_the_action_entropy_runs() -> None:
    from sb3_latent_bonus.experiments.benchmark import BenchmarkConfig

    config = BenchmarkConfig(entropy_beta=0.05, entropy_bounded=True)
    spec = config.run_spec("action_entropy", 1_000_000, 0)
    assert (spec.entropy_beta, spec.entropy_bounded) == (0.05, True)
    other = config.run_spec("none", 1_000_000, 0)  # a run without the bonus keeps its spec, so it resumes
    assert asdict(other) == asdict(BenchmarkConfig().run_spec("none", 1_000_000, 0))
    with pytest.raises(ValueError, match="entropy_bounded is for method 'action_entropy', got method 'full'"):
        RunSpec(method="full", entropy_bounded=True)
    with pytest.raises(ValueError, match="entropy_bounded must be True or False"):
        RunSpec(method="action_entropy", entropy_bounded="yes")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="entropy_bounded must be true or false"):
        BenchmarkConfig(entropy_bounded=1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="entropy_beta must be a number >= 0"):
        BenchmarkConfig(entropy_beta=-0.1)


def test_a_bounded_action_entropy_run_rewards_less_for_the_same_first_actions(tmp_path: Path) -> None:
    """The first rollout's actions do not depend on the bonus, so the bounded bonus of the same
    actions is the paper's plus the tanh correction, which is negative."""
    from sb3_latent_bonus.experiments.diagnose import read_progress

    raw = {}
    for bounded in (False, True):
        spec = RunSpec(method="action_entropy", entropy_bounded=bounded, total_steps=512, n_envs=2, n_steps=64)
        result = run_one(spec, tmp_path / str(bounded))
        assert result["spec"]["entropy_bounded"] is bounded
        raw[bounded] = read_progress(tmp_path / str(bounded) / "progress.csv")["bonus/raw_mean"]
    assert raw[True][0] < raw[False][0]


@pytest.mark.parametrize(("algo", "settings"), [("trpo", {"target_kl": 0.05}), ("ppo", {"clip_range": 0.4})])
def test_success_settings_are_added_to_a_run_and_logged(tmp_path: Path, algo: str, settings: dict) -> None:
    from sb3_latent_bonus.experiments.benchmark import BenchmarkConfig
    from sb3_latent_bonus.experiments.diagnose import read_progress

    # the rollout in which the first episodes end is trained on with the old settings
    spec = _rewarded_spec(algo, success_settings={"settings": settings})
    result = run_one(spec, tmp_path / "r")
    progress = read_progress(tmp_path / "r" / "progress.csv")
    import numpy as np

    np.testing.assert_array_equal(progress["train/settings_on"], [0, 0, 1, 1])
    if algo == "ppo":
        # a row's train/ keys are the update before it (SB3 dumps before it trains)
        np.testing.assert_array_equal(progress["train/clip_range"], [np.nan, 0.2, 0.2, 0.4])
    assert result["spec"]["success_settings"] == {"settings": settings}
    config = BenchmarkConfig(success_settings={"settings": {"target_kl": 0.05}})
    assert config.run_spec("none", 1_000_000, 0).success_settings == {"settings": {"target_kl": 0.05}}


def test_a_run_trains_on_one_blas_thread(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from tests_support import blas_threads

    from sb3_latent_bonus.experiments.run import EpisodeRecorder

    seen: list[list[int]] = []
    rollout_end = EpisodeRecorder._on_rollout_end

    def spy(self: EpisodeRecorder) -> None:
        seen.append(blas_threads())
        rollout_end(self)

    monkeypatch.setattr(EpisodeRecorder, "_on_rollout_end", spy)
    spec = RunSpec(method="none", total_steps=128, n_envs=2, n_steps=64, algo_kwargs={"batch_size": 64})
    run_one(spec, tmp_path / "r")
    assert len(seen) == 1 and all(threads and set(threads) == {1} for threads in seen)


def test_make_model_merges_the_defaults_under_the_arguments() -> None:
    from stable_baselines3.common.env_util import make_vec_env

    from sb3_latent_bonus import ENV_ID
    from sb3_latent_bonus.experiments.algorithms import FastPPO, FastTRPO, LeanMlpPolicy

    venv = make_vec_env(ENV_ID, n_envs=2, env_kwargs={"task_id": 1_000_000})
    trpo = make_model("trpo", venv, 64, 0, {"target_kl": 0.05, "policy_kwargs": {"net_arch": [16]}})
    assert type(trpo) is FastTRPO and isinstance(trpo.policy, LeanMlpPolicy) and trpo.n_steps == 64
    assert trpo.target_kl == 0.05 and trpo.n_critic_updates == 20 and trpo.batch_size == 128  # defaults kept
    assert trpo.policy_kwargs == {"optimizer_kwargs": {"fused": True}, "net_arch": [16]}
    ppo = make_model("ppo", venv, 128, 0)
    assert type(ppo) is FastPPO and ppo.batch_size == 256 and str(ppo.device) == "cpu"
    with pytest.raises(ValueError, match="algo must be one of"):
        make_model("sac", venv, 32, 0)

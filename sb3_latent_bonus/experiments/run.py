"""One training run of the paper's comparison: a method (a row of
:data:`~sb3_latent_bonus.experiments.methods.METHODS`) on a new task, with its results."""

from __future__ import annotations

import itertools
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

from sb3_latent_bonus.callbacks import (
    GaussianOnSuccess,
    MaxActionStd,
    RolloutLengthOnSuccess,
    SelfImitationCallback,
    SettingsOnSuccess,
)
from sb3_latent_bonus.envs.tasks import NEW_TASK_ID_OFFSET
from sb3_latent_bonus.experiments.methods import METHODS as METHOD_TABLE
from sb3_latent_bonus.experiments.methods import get_method
from sb3_latent_bonus.serialization import atomic_write_text

METHODS = tuple(METHOD_TABLE)
#: algorithm -> the arguments a run gives it unless ``algo_kwargs`` says otherwise.
#: TRPO is :class:`~sb3_latent_bonus.experiments.algorithms.FastTRPO` (Fisher-vector products on
#: every 5th sample) with the critic settings the presets always had; PPO runs with
#: minibatches of 256 (SB3's default is 64). Both learnt at least as well as the settings before
#: 0.2 on the validation tasks; larger critic minibatches and shorter rollouts make a run cheaper
#: still but learnt less there (docs: "Experiments", *Throughput*), so they are opt-in
#: (:data:`FAST_SETTINGS`). Since 0.4 both use torch's fused Adam (the same update to float
#: rounding, cheaper on CPU); a run's ``algo_kwargs["policy_kwargs"]`` is merged into
#: :data:`POLICY_DEFAULTS` key by key. Since 0.4 the policy is
#: :class:`~sb3_latent_bonus.experiments.algorithms.LeanMlpPolicy`: ``MlpPolicy``'s steps bit for
#: bit, with less overhead per call; and PPO is
#: :class:`~sb3_latent_bonus.experiments.algorithms.FastPPO`: SB3's update with a hand-written
#: gradient (autograd's to float rounding).
ALGO_DEFAULTS: dict[str, dict[str, Any]] = {
    "trpo": {
        "target_kl": 0.02,
        "n_critic_updates": 20,
        "learning_rate": 1e-3,
        "batch_size": 128,
        "fisher_subsample": 5,
    },
    "ppo": {"batch_size": 256},
}
#: the ``policy_kwargs`` every run's policy gets unless its ``algo_kwargs`` says otherwise.
POLICY_DEFAULTS: dict[str, Any] = {"optimizer_kwargs": {"fused": True}}
#: the :class:`~sb3_latent_bonus.callbacks.SelfImitationCallback` arguments every run with
#: ``self_imitation`` gets unless that dict says otherwise: torch's fused Adam, as the policy's
#: (since 0.4, after the PPO grid at 500k steps; the same steps to float rounding, cheaper on CPU).
SELF_IMITATION_DEFAULTS: dict[str, Any] = {"optimizer_kwargs": {"fused": True}}
#: The faster per-run settings measured in the docs, for a config file or ``dataclasses.replace``
#: of a :class:`RunSpec`: 16 envs x 128 steps, minibatches of 512, Fisher products on every 5th sample.
FAST_SETTINGS: dict[str, dict[str, Any]] = {
    "trpo": {"n_envs": 16, "n_steps": 128, "algo_kwargs": {"batch_size": 512, "fisher_subsample": 5}},
    "ppo": {"n_envs": 16, "n_steps": 128, "algo_kwargs": {"batch_size": 512}},
}
ALGOS = tuple(ALGO_DEFAULTS)
VEC_ENVS = ("pusher", "dummy")
RESULTS_FILE = "results.json"
#: the :class:`RunSpec` fields that add a callback to the run (every method alike), with its class.
_CALLBACK_SETTINGS: dict[str, type[BaseCallback]] = {
    "self_imitation": SelfImitationCallback,
    "rollout_schedule": RolloutLengthOnSuccess,
    "action_std_cap": MaxActionStd,
    "success_settings": SettingsOnSuccess,
    "gaussian_on_success": GaussianOnSuccess,  # last: the std it matches is the policy's after the others' changes
}
#: the arguments those callbacks get unless a run's own say otherwise.
_CALLBACK_DEFAULTS: dict[str, dict[str, Any]] = {"self_imitation": SELF_IMITATION_DEFAULTS}


def _callback(name: str, arguments: dict[str, Any]) -> BaseCallback:
    """The callback a run's ``name`` setting adds: its own ``arguments`` over the defaults."""
    return _CALLBACK_SETTINGS[name](**{**_CALLBACK_DEFAULTS.get(name, {}), **arguments})


@dataclass
class RunSpec:
    """Everything that defines one run (saved as the run's resolved config).

    :param method: a name of :data:`~sb3_latent_bonus.experiments.methods.METHODS`.
    :param algo: ``"trpo"`` (the paper's) or ``"ppo"``.
    :param task_id: the new task.
    :param seed: the run's seed.
    :param total_steps: training budget in env steps.
    :param n_envs: parallel envs.
    :param vec_env: ``"pusher"`` (:class:`~sb3_latent_bonus.envs.vector.PusherVecEnv`, N arenas
        without N wrapper chains) or ``"dummy"`` (SB3's ``make_vec_env``); both give the same
        steps, so the same run learns the same either way.
    :param n_steps: rollout length per env.
    :param beta: bonus weight or schedule dict (state-bonus methods).
    :param success_threshold: switch the bonus off once this fraction of the last 100 episodes
        succeeded (``None``: never).
    :param encoder: path of the encoder (``latent`` only).
    :param entropy_beta: weight of the action-entropy bonus.
    :param entropy_bounded: the action-entropy bonus of the action squashed into the action box
        (:class:`~sb3_latent_bonus.callbacks.ActionEntropyBonusCallback`'s ``bounded``), which
        a wider std cannot raise without bound; ``False`` (default): the paper's.
    :param window_steps: success is measured over the episodes of the last this many steps.
    :param env_kwargs: more arguments of the env.
    :param algo_kwargs: more arguments of the algorithm.
    :param bonus_kwargs: more arguments of the state bonus
        (:class:`~sb3_latent_bonus.wrappers.VecLatentEntropyBonus` and
        :class:`~sb3_latent_bonus.bonus.BonusModel`; state-bonus methods only).
    :param self_imitation: arguments of a
        :class:`~sb3_latent_bonus.callbacks.SelfImitationCallback` that the run adds (every
        method alike; ``{}`` for its defaults, over :data:`SELF_IMITATION_DEFAULTS`), or
        ``None`` (default) for none.
    :param rollout_schedule: arguments of a
        :class:`~sb3_latent_bonus.callbacks.RolloutLengthOnSuccess` that the run adds (every
        method alike), e.g. ``{"n_steps": 128}``: rollouts of ``n_steps`` from the first
        successful episode on; ``None`` (default): the rollout length stays ``n_steps``.
    :param action_std_cap: arguments of a :class:`~sb3_latent_bonus.callbacks.MaxActionStd`
        that the run adds (every method alike), e.g. ``{"max_std": 1.0, "n_successes": 1}``;
        ``None`` (default): no cap.
    :param success_settings: arguments of a
        :class:`~sb3_latent_bonus.callbacks.SettingsOnSuccess` that the run adds (every method
        alike), e.g. ``{"settings": {"learning_rate": 1e-3, "clip_range": 0.4}}``: the
        algorithm's settings from the first successful episode on; ``None`` (default): none.
    :param gaussian_on_success: arguments of a
        :class:`~sb3_latent_bonus.callbacks.GaussianOnSuccess` that the run adds (every method
        alike; ``{}`` for its defaults): a gSDE policy (``algo_kwargs`` with ``use_sde``)
        becomes a Gaussian one from the first successful episode on; ``None`` (default): none.
    """

    method: str
    algo: str = "trpo"
    task_id: int = NEW_TASK_ID_OFFSET
    seed: int = 0
    total_steps: int = 200_000
    n_envs: int = 8
    n_steps: int = 256
    vec_env: str = "pusher"
    beta: float | dict[str, Any] = 0.1
    success_threshold: float | None = None
    encoder: str | None = None
    entropy_beta: float = 0.01
    entropy_bounded: bool = False
    window_steps: int = 20_000
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    bonus_kwargs: dict[str, Any] = field(default_factory=dict)
    self_imitation: dict[str, Any] | None = None
    rollout_schedule: dict[str, Any] | None = None
    action_std_cap: dict[str, Any] | None = None
    success_settings: dict[str, Any] | None = None
    gaussian_on_success: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        method = get_method(self.method)
        for name in _CALLBACK_SETTINGS:
            arguments = getattr(self, name)
            if arguments is None:
                continue
            if not isinstance(arguments, dict):
                raise ValueError(f"{name} must be a dict of arguments or None, got {arguments!r}")
            try:
                _callback(name, arguments)  # its own checks name the argument
            except TypeError as exc:
                raise ValueError(f"{name}: {exc}") from exc
        if self.gaussian_on_success is not None and not self.algo_kwargs.get("use_sde"):
            raise ValueError("gaussian_on_success replaces gSDE's noise: it needs algo_kwargs with use_sde: true")
        if not isinstance(self.entropy_bounded, bool):
            raise ValueError(f"entropy_bounded must be True or False, got {self.entropy_bounded!r}")
        if self.entropy_bounded and not method.action_entropy:
            raise ValueError(f"entropy_bounded is for method 'action_entropy', got method {self.method!r}")
        if self.bonus_kwargs and not method.state_bonus:
            raise ValueError(f"bonus_kwargs are for the state-bonus methods; method {self.method!r} has no state bonus")
        if self.algo not in ALGOS:
            raise ValueError(f"algo must be one of {ALGOS}, got {self.algo!r}")
        if self.vec_env not in VEC_ENVS:
            raise ValueError(f"vec_env must be one of {VEC_ENVS}, got {self.vec_env!r}")
        if method.needs_encoder and not self.encoder:
            raise ValueError(f"method {self.method!r} needs encoder=PATH (from train-encoder)")
        if self.total_steps < self.n_envs * self.n_steps:
            raise ValueError(
                f"total_steps={self.total_steps} is less than one rollout "
                f"(n_envs * n_steps = {self.n_envs * self.n_steps})"
            )

    @property
    def run_id(self) -> str:
        return f"{self.algo}-{self.method}-task{self.task_id}-seed{self.seed}"


class EpisodeRecorder(BaseCallback):
    """Records the task return and success of every finished training episode, with the step.

    A run's success is an episode whose task return is positive: the object of interest
    reached the goal at least once. Each rollout it logs ``rollout/reached_rate``, that success
    over the last ``window`` finished episodes, for every method (SB3's own
    ``rollout/success_rate`` is ``info["is_success"]`` at the episode's last step: the object
    still at the goal when time ran out).

    It also keeps the observations of the first successful episode (:attr:`first_success`,
    ``(steps + 1, obs_dim)`` from the reset observation on; ``None`` until one ends), so that
    a diagnosis can show it beside what the trained policy does.
    """

    def __init__(self, window: int = 100) -> None:
        super().__init__()
        self.episodes: list[tuple[int, float, bool]] = []
        self.window = window
        self.first_success: np.ndarray | None = None
        self.first_success_step: int | None = None
        self._current: list[list[np.ndarray]] = []

    def _on_training_start(self) -> None:
        obs = self.model._last_obs  # the reset observations the first step starts from
        self._current = [[np.array(o, copy=True)] for o in obs] if isinstance(obs, np.ndarray) else []

    def _on_step(self) -> bool:
        new_obs = self.locals.get("new_obs")
        track: np.ndarray | None = None  # the observations, while no episode has succeeded yet
        if self.first_success is None and isinstance(new_obs, np.ndarray) and len(self._current) == len(new_obs):
            track = new_obs
        for i, (info, done) in enumerate(zip(self.locals["infos"], self.locals["dones"])):
            if track is not None:
                last = info.get("terminal_observation", track[i]) if done else track[i]
                self._current[i].append(np.array(last, copy=True))
            if not done:
                continue
            ep = info.get("extrinsic_episode") or info.get("episode")
            if ep is not None:
                success = float(ep["r"]) > 0
                self.episodes.append((int(self.num_timesteps), float(ep["r"]), success))
                if track is not None and success and self.first_success is None:
                    self.first_success = np.asarray(self._current[i])
                    self.first_success_step = int(self.num_timesteps)
            if track is not None:
                self._current[i] = [np.array(track[i], copy=True)]
        return True

    def _on_rollout_end(self) -> None:
        recent = self.episodes[-self.window :]
        if recent:
            self.logger.record("rollout/reached_rate", float(np.mean([e[2] for e in recent])))


def summarise(
    episodes: list[tuple[int, float, bool]], total_steps: int, window_steps: int, bins: int = 20
) -> dict[str, Any]:
    """Learning curves (binned by steps) and the run's metrics from its finished episodes."""
    steps = np.array([e[0] for e in episodes], dtype=np.int64)
    returns = np.array([e[1] for e in episodes])
    success = np.array([e[2] for e in episodes], dtype=bool)
    edges = np.linspace(0, total_steps, bins + 1)
    curve_steps: list[float] = []
    curve_return: list[float | None] = []
    curve_success: list[float | None] = []
    for lo, hi in itertools.pairwise(edges):
        m = (steps > lo) & (steps <= hi)
        curve_steps.append(float(hi))
        curve_return.append(float(returns[m].mean()) if m.any() else None)  # None: no episode ended there
        curve_success.append(float(success[m].mean()) if m.any() else None)
    last = steps > total_steps - window_steps
    first = int(steps[success][0]) if success.any() else None
    return {
        "n_episodes": len(episodes),
        "final_success": float(success[last].mean()) if last.any() else 0.0,
        "final_return": float(returns[last].mean()) if last.any() else 0.0,
        "steps_to_first_success": first,
        "curve": {"steps": curve_steps, "return": curve_return, "success": curve_success},
    }


def _resolved(stored: Any) -> Any:
    """A stored spec with the fields added since it was written at their defaults."""
    if not isinstance(stored, dict):
        return stored
    try:
        return json.loads(json.dumps(asdict(RunSpec(**stored))))
    except (TypeError, ValueError):
        return stored


def tensorboard_available() -> bool:
    """True if the ``tensorboard`` package (``pip install "sb3-latent-bonus[tensorboard]"``) is there."""
    import importlib.util

    return importlib.util.find_spec("tensorboard") is not None


def make_model(
    algo: str, venv: Any, n_steps: int, seed: int, algo_kwargs: dict[str, Any] | None = None
) -> OnPolicyAlgorithm:
    """The model a run trains: :class:`~sb3_latent_bonus.experiments.algorithms.FastTRPO` or
    :class:`~sb3_latent_bonus.experiments.algorithms.FastPPO` with
    :class:`~sb3_latent_bonus.experiments.algorithms.LeanMlpPolicy` on the CPU, with
    :data:`ALGO_DEFAULTS` and :data:`POLICY_DEFAULTS` under ``algo_kwargs`` (its
    ``policy_kwargs`` merged key by key).

    It turns off ``torch.distributions``' argument validation for the process: the checks cost a
    sixth of each policy forward, and the policy builds its distributions from its own outputs
    only, whose finiteness its losses would show.

    :param algo: one of :data:`ALGOS`.
    """
    import torch

    from sb3_latent_bonus.experiments.algorithms import FastPPO, FastTRPO, LeanMlpPolicy

    if algo not in ALGO_DEFAULTS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    kwargs = {**ALGO_DEFAULTS[algo], **(algo_kwargs or {})}
    kwargs["policy_kwargs"] = {**POLICY_DEFAULTS, **dict(kwargs.get("policy_kwargs") or {})}
    torch.distributions.Distribution.set_default_validate_args(False)
    algo_class: Any = FastTRPO if algo == "trpo" else FastPPO
    model: OnPolicyAlgorithm = algo_class(LeanMlpPolicy, venv, n_steps=n_steps, seed=seed, device="cpu", **kwargs)
    return model


def run_one(spec: RunSpec, out_dir: str | Path, tensorboard: bool | None = None) -> dict[str, Any]:
    """Train ``spec`` and write its folder: config, CSV log, model, bonus state, results.

    A folder that already holds results is not run again (resumable); its results are returned.

    :param tensorboard: also write TensorBoard event files (``tb/``) with the same keys as the
        CSV log, SB3's and the ``bonus/`` and ``vae/`` ones. ``None`` (default): when the
        ``tensorboard`` package is installed.

    It sets torch's threads to 1 and turns off ``torch.distributions``' argument validation
    (``Distribution.set_default_validate_args(False)``) for the process, and trains with NumPy's
    BLAS on one thread (:func:`~sb3_latent_bonus.numpy_nn.single_blas_thread`).
    """
    import torch
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.logger import configure

    from sb3_latent_bonus import ENV_ID
    from sb3_latent_bonus.envs.vector import make_pusher_vec_env
    from sb3_latent_bonus.numpy_nn import single_blas_thread
    from sb3_latent_bonus.wrappers import VecLatentEntropyBonus

    out = Path(out_dir)
    done = out / RESULTS_FILE
    if done.exists():
        loaded: dict[str, Any] = json.loads(done.read_text())
        if _resolved(loaded.get("spec")) != json.loads(json.dumps(asdict(spec))):
            raise ValueError(
                f"{out} holds a finished run with other settings ({loaded.get('run_id')}); "
                "use another output folder, or delete it to run again"
            )
        return loaded
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "config.json", json.dumps(asdict(spec), indent=1) + "\n")
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    env_kwargs = {"task_id": spec.task_id, **spec.env_kwargs}
    if spec.vec_env == "pusher":
        venv: Any = make_pusher_vec_env(n_envs=spec.n_envs, seed=spec.seed, env_kwargs=env_kwargs)
    else:
        venv = make_vec_env(ENV_ID, n_envs=spec.n_envs, seed=spec.seed, env_kwargs=env_kwargs)
    layout = venv.get_attr("layout", [0])[0]
    setup = get_method(spec.method).apply(
        venv,
        layout,
        encoder=spec.encoder,
        beta=spec.beta,
        success_threshold=spec.success_threshold,
        entropy_beta=spec.entropy_beta,
        entropy_bounded=spec.entropy_bounded,
        **spec.bonus_kwargs,
    )
    recorder = EpisodeRecorder()
    model = make_model(spec.algo, setup.venv, spec.n_steps, spec.seed, {**setup.algo_kwargs, **spec.algo_kwargs})
    use_tb = tensorboard_available() if tensorboard is None else tensorboard
    if use_tb and not tensorboard_available():
        raise ValueError('tensorboard=True needs the tensorboard package: pip install "sb3-latent-bonus[tensorboard]"')
    logger = configure(str(out), ["csv"])
    if use_tb:
        from stable_baselines3.common.logger import Logger, make_output_format

        logger = Logger(str(out), [*logger.output_formats, make_output_format("tensorboard", str(out / "tb"))])
    model.set_logger(logger)
    callbacks = [recorder, *setup.callbacks]
    for name in _CALLBACK_SETTINGS:  # self-imitation first: the std cap clamps after it
        arguments = getattr(spec, name)
        if arguments is not None:
            callbacks.append(_callback(name, arguments))
    with single_blas_thread():
        model.learn(spec.total_steps, callback=callbacks)
    model.save(out / "model.zip")
    if isinstance(setup.venv, VecLatentEntropyBonus):
        setup.venv.save_bonus(out / "model_bonus.pt")
    if recorder.first_success is not None and recorder.first_success_step is not None:
        np.savez(out / "first_success.npz", obs=recorder.first_success, step=np.int64(recorder.first_success_step))
    results = {
        "run_id": spec.run_id,
        "spec": asdict(spec),
        "seconds": time.perf_counter() - t0,
        **summarise(recorder.episodes, spec.total_steps, spec.window_steps),
    }
    atomic_write_text(done, json.dumps(results, indent=1) + "\n")
    setup.venv.close()
    return results

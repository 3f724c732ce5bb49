"""The steps of the method as file-to-file calls, one per command of the CLI: train an
encoder from a folder of logs, and inspect what a saved encoder's ``z`` encodes.

They work on any logs: the state factors come from the logs' manifests (``metadata["factors"]``,
written by the pusher's ``collect`` and by ``RolloutLogger(factors=...)``) or from the caller.
For pusher logs, held-out new-task rollouts for the probes come from the scripted pusher.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sb3_latent_bonus.data import PriorTaskDataset, load_task_log, task_log_folders
from sb3_latent_bonus.encoder import (
    EncoderHistory,
    MultiHeadRewardNet,
    input_indices_from_spec,
    plot_history,
    split_indices,
    train_encoder,
)
from sb3_latent_bonus.inspect_encoder import EncoderReport, inspect_feature_map, plot_report, reward_quality


@dataclass(frozen=True)
class TrainedEncoder:
    """What :func:`train_encoder_files` wrote."""

    path: Path
    loss_figure: Path
    history: EncoderHistory
    dataset: str


def check_writable(path: str | Path, what: str) -> Path:
    """Raise ``ValueError`` naming ``what`` if ``path`` cannot be written (checked before long work)."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{what}: {path} is a folder; give a file path")
    parent = path.parent
    parent.mkdir(parents=True, exist_ok=True)
    if not parent.is_dir():
        raise ValueError(f"{what}: {parent} is not a folder")
    probe = parent / f".{path.name}.write-test"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise ValueError(f"{what}: cannot write to {parent} ({exc.strerror})") from None
    return path


def train_encoder_files(
    data: str | Path | list[str],
    out: str | Path,
    inputs: str = "no-goal",
    progress: bool = True,
    minari: bool = False,
    **train_kwargs: Any,
) -> TrainedEncoder:
    """Train the multi-headed reward encoder on the logs in ``data`` and save it to ``out``
    (with its loss curves beside it, ``out`` with suffix ``.loss.png``).

    :param data: a folder of task logs (``PriorTaskDataset``), or with ``minari=True`` Minari
        dataset ids or folders, one per task (``PriorTaskDataset.from_minari``).
    :param out: the encoder file.
    :param inputs: which observation entries it reads (see
        :func:`~sb3_latent_bonus.encoder.input_indices_from_spec`; ``"no-goal"`` leaves out the
        logs' ``goal`` factor).
    :param train_kwargs: arguments of :func:`~sb3_latent_bonus.encoder.train_encoder`.
    """
    out = check_writable(out, "out")
    if minari:
        dataset = PriorTaskDataset.from_minari([data] if isinstance(data, (str, Path)) else list(data))
    else:
        dataset = PriorTaskDataset(data)
    indices = input_indices_from_spec(inputs, dataset.obs_shape[0], dataset.factors)
    net, history = train_encoder(dataset, input_indices=indices, progress=progress, **train_kwargs)
    net.save(out)
    png = plot_history(history, out.with_suffix(".loss.png"))
    return TrainedEncoder(out, png, history, repr(dataset))


def _pusher_probe_states(dataset: PriorTaskDataset, n_new_tasks: int, seed: int) -> list[np.ndarray]:
    from sb3_latent_bonus.envs.scripted import pusher_new_task_states
    from sb3_latent_bonus.envs.tasks import task_split

    env_kwargs = dict(dataset.metadata.get("env_kwargs") or {})
    for key in ("task_id", "randomize_distractors"):  # a new task keeps its own layout
        env_kwargs.pop(key, None)
    return pusher_new_task_states(task_split(0, n_new_tasks).new, seed=seed, **env_kwargs)


def inspect_encoder_files(
    encoder: str | Path,
    data: str | Path,
    factors: dict[str, slice | list[int]] | None = None,
    new_data: str | Path | None = None,
    n_new_tasks: int = 5,
    png: str | Path | None = None,
    seed: int = 0,
) -> tuple[EncoderReport, Path]:
    """Measure which state factors move the ``z`` of the encoder saved at ``encoder``, on the
    validation split of the logs it was trained on; write the figure (default: beside the
    encoder, suffix ``.inspect.png``).

    :param factors: name -> slice or indices; default: the logs' own (their manifest).
    :param new_data: logs of held-out new tasks for the within-task probes; default: scripted
        rollouts of ``n_new_tasks`` new tasks for pusher logs, none for others.
    """
    from sb3_latent_bonus import ENV_ID

    net = MultiHeadRewardNet.load(encoder)
    dataset = PriorTaskDataset(data)
    meta = dataset.metadata
    if factors is None:
        if dataset.factors is None:
            raise ValueError(
                f"the logs in {data} do not name their state factors (manifest metadata 'factors'); "
                "pass factors (--factors NAME=START:STOP,...)"
            )
        factors = dict(dataset.factors)
        static: Sequence[str] = meta.get("static_factors", ())
        interest, agent = meta.get("interest_factor"), meta.get("agent_factor")
    else:
        static, interest, agent = [f for f in ("goal",) if f in factors], None, None
        if meta.get("factors") and set(factors) == set(meta["factors"]):
            static = meta.get("static_factors", static)
            interest, agent = meta.get("interest_factor"), meta.get("agent_factor")
    out_png = Path(png) if png is not None else Path(encoder).with_suffix(".inspect.png")
    fraction = float(net.extra.get("val_fraction", 0.1))
    _, val = split_indices(dataset, fraction, int(net.extra.get("split_seed", 0)))
    states = np.concatenate([log.obs[idx] for log, idx in zip(dataset.tasks, val)])
    if new_data is not None:  # rollouts of new tasks: no reward checks
        new_states = [load_task_log(folder).obs for folder in task_log_folders(new_data)]
    elif meta.get("env_id") == ENV_ID:
        new_states = _pusher_probe_states(dataset, n_new_tasks, seed)
    else:
        new_states = []
    report = inspect_feature_map(
        net.feature_map(), states, factors, new_states, static=static, interest=interest, agent=agent, seed=seed
    )
    report.reward = reward_quality(net, dataset, val)
    return report, plot_report(report, out_png)

"""The multi-headed reward encoder (Section 4.1 of the paper).

Shared layers ``h_shared(s)`` end in a linear bottleneck ``z`` of size ``p``; one small head per
prior task regresses that task's reward from ``z``, trained only on that task's samples. The
frozen shared layers are the feature map of the bonus on a new task.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from sb3_latent_bonus.data import PriorTaskDataset, oversample_indices
from sb3_latent_bonus.features import FeatureMap
from sb3_latent_bonus.numpy_nn import NumpyMLP
from sb3_latent_bonus.serialization import FormatError, load_state, save_state

ENCODER_FORMAT_VERSION = 1


def _mlp(sizes: Sequence[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


def _check_stored_config(state: dict[str, Any]) -> None:
    """Check a stored encoder's config against its weights before allocating anything: a
    corrupt or hand-edited config must not ask for absurd layer sizes."""
    config, weights = state.get("config"), state.get("state_dict")
    if not isinstance(config, dict) or not isinstance(weights, dict):
        raise FormatError("the encoder file has no config or no state_dict")
    keys = {"obs_dim", "n_tasks", "latent_dim", "hidden", "head_hidden", "input_indices"}
    if set(config) != keys:
        raise FormatError(f"the encoder file's config has keys {sorted(config)}, expected {sorted(keys)}")
    ints = [config["obs_dim"], config["n_tasks"], config["latent_dim"], config["head_hidden"], *config["hidden"]]
    if not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in ints):
        raise FormatError(f"the encoder file's config holds sizes that are not non-negative ints: {config}")
    n_in, latent, n_tasks = len(config["input_indices"]), config["latent_dim"], config["n_tasks"]
    sizes = [n_in, *config["hidden"], latent]
    h = config["head_hidden"] or latent
    implied = sum(a * b + b for a, b in itertools.pairwise(sizes)) + n_tasks * (latent * h + 2 * h + 1)
    implied += 3 * n_in + 2 * latent  # input_index, obs_mean, obs_std, z_mean, z_std
    stored = sum(int(t.numel()) for t in weights.values() if isinstance(t, torch.Tensor))
    if implied != stored:
        raise FormatError(
            f"the encoder file's config implies {implied} stored numbers but its weights hold {stored}: "
            "the file is corrupt or its config was edited"
        )


def _uniform(shape: tuple[int, ...], fan_in: int) -> torch.Tensor:
    bound = 1.0 / math.sqrt(fan_in)
    return torch.empty(shape).uniform_(-bound, bound)


class MultiHeadRewardNet(nn.Module):
    """Shared ReLU MLP (default 64-64) ending in a linear bottleneck ``z`` (size ``latent_dim``),
    then one head per prior task (``latent_dim -> head_hidden -> 1``).

    Input normalisation (``obs_mean``, ``obs_std``) and the statistics of ``z`` over the
    training data (``z_mean``, ``z_std``, used to scale the feature map) are buffers of the
    model and are saved with it.

    :param obs_dim: size of the full observation.
    :param n_tasks: number of heads.
    :param latent_dim: size ``p`` of the bottleneck ``z``.
    :param hidden: sizes of the shared hidden layers.
    :param head_hidden: hidden size of each head (0: a linear head ``latent_dim -> 1`` through
        a linear layer of width ``latent_dim``).
    :param input_indices: the observation entries the encoder reads (``None``: all). For the
        pusher the default pipeline leaves the goal out (see :func:`train_encoder`).
    """

    input_index: torch.Tensor
    obs_mean: torch.Tensor
    obs_std: torch.Tensor
    z_mean: torch.Tensor
    z_std: torch.Tensor

    def __init__(
        self,
        obs_dim: int,
        n_tasks: int,
        latent_dim: int = 4,
        hidden: Sequence[int] = (64, 64),
        head_hidden: int = 64,
        input_indices: Sequence[int] | None = None,
    ) -> None:
        super().__init__()
        if obs_dim < 1 or n_tasks < 1 or latent_dim < 1:
            raise ValueError(f"obs_dim, n_tasks and latent_dim must be >= 1, got {obs_dim}, {n_tasks}, {latent_dim}")
        indices = list(range(obs_dim)) if input_indices is None else [int(i) for i in input_indices]
        if not indices or min(indices) < 0 or max(indices) >= obs_dim:
            raise ValueError(f"input_indices must be indices of an observation of size {obs_dim}, got {input_indices}")
        self.config: dict[str, Any] = {
            "obs_dim": obs_dim,
            "n_tasks": n_tasks,
            "latent_dim": latent_dim,
            "hidden": list(hidden),
            "head_hidden": head_hidden,
            "input_indices": indices,
        }
        self.obs_dim = obs_dim
        self.latent_dim = latent_dim
        #: information saved with the model: prior task ids, loss history, ...
        self.extra: dict[str, Any] = {}
        self.register_buffer("input_index", torch.tensor(indices, dtype=torch.long))
        self.register_buffer("obs_mean", torch.zeros(len(indices)))
        self.register_buffer("obs_std", torch.ones(len(indices)))
        self.register_buffer("z_mean", torch.zeros(latent_dim))
        self.register_buffer("z_std", torch.ones(latent_dim))
        self.shared = _mlp([len(indices), *hidden, latent_dim])
        # All heads as batched tensors (one einsum instead of 2 x n_tasks small layers); the
        # initialisation is nn.Linear's, U(-1/sqrt(fan_in), 1/sqrt(fan_in)).
        h = head_hidden or latent_dim
        self.head_w1 = nn.Parameter(_uniform((n_tasks, latent_dim, h), latent_dim))
        self.head_b1 = nn.Parameter(_uniform((n_tasks, h), latent_dim))
        self.head_w2 = nn.Parameter(_uniform((n_tasks, h), h))
        self.head_b2 = nn.Parameter(_uniform((n_tasks,), h))
        self.linear_heads = not head_hidden

    def encode(self, obs: torch.Tensor) -> torch.Tensor:
        """``z = h_shared(s)`` for a batch of raw observations ``(n, obs_dim)``."""
        x = obs.index_select(1, self.input_index)
        return self.shared((x - self.obs_mean) / self.obs_std)

    def heads(self, z: torch.Tensor) -> torch.Tensor:
        """Every head's reward prediction for a batch of latents: ``(n, n_tasks)``."""
        h = torch.einsum("np,kph->nkh", z, self.head_w1) + self.head_b1
        if not self.linear_heads:
            h = torch.relu(h)
        return (h * self.head_w2).sum(-1) + self.head_b2

    def own_heads(self, z: torch.Tensor) -> torch.Tensor:
        """Head k on the latents of task k only: ``z`` is ``(n_tasks, b, p)``, the result
        ``(n_tasks, b)``. Ten times less work than :meth:`heads` on all rows while training."""
        h = torch.baddbmm(self.head_b1.unsqueeze(1), z, self.head_w1)
        if not self.linear_heads:
            h = torch.relu(h)
        return (h * self.head_w2.unsqueeze(1)).sum(-1) + self.head_b2.unsqueeze(1)

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``(z, rewards)``: rewards of every head, ``(n, n_tasks)``."""
        z = self.encode(obs)
        return z, self.heads(z)

    def feature_map(self, scale: float = 0.5) -> EncoderFeatures:
        """The frozen shared layers as a feature map for the bonus (see :class:`EncoderFeatures`)."""
        return EncoderFeatures(self, scale=scale)

    def save(self, path: str | Path, extra: dict[str, Any] | None = None) -> Path:
        """One file: config, state_dict and format version (loads without unpickling code)."""
        return save_state(
            path,
            "reward_encoder",
            ENCODER_FORMAT_VERSION,
            {"config": self.config, "state_dict": self.state_dict(), "extra": {**self.extra, **(extra or {})}},
        )

    @classmethod
    def load(cls, path: str | Path) -> MultiHeadRewardNet:
        """Load a file written by :meth:`save`."""
        state = load_state(path, "reward_encoder", (ENCODER_FORMAT_VERSION,))
        return cls.from_state(state)

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> MultiHeadRewardNet:
        _check_stored_config(state)
        net = cls(**state["config"])
        net.load_state_dict(state["state_dict"])
        net.extra = dict(state.get("extra", {}))
        net.eval()
        return net

    def __repr__(self) -> str:
        c = self.config
        return (
            f"MultiHeadRewardNet(obs_dim={c['obs_dim']}, inputs={len(c['input_indices'])}, n_tasks={c['n_tasks']}, "
            f"latent_dim={c['latent_dim']}, hidden={tuple(c['hidden'])}, head_hidden={c['head_hidden']})"
        )


class EncoderFeatures(FeatureMap):
    """The learned feature map: ``phi(s) = scale * (z(s) - z_mean) / z_std``.

    ``z`` is standardised with its statistics over the prior-task data and scaled to
    ``scale`` (default 0.5, about the spread of positions in the pusher's arena, so that the
    VAE's ``decoder_std`` resolves the same distances for the learned map as for the oracle
    ``o_0``). Runs in NumPy, in float32 like the torch model (a rollout of 2,048 states is
    scored in one batch, where float32 halves the cost), and returns float64.

    :param net: a trained :class:`MultiHeadRewardNet` (frozen: later training does not change
        this map).
    :param scale: the standard deviation of each feature over the prior-task data.
    """

    kind = "encoder"

    def __init__(self, net: MultiHeadRewardNet, scale: float = 0.5) -> None:
        if not scale > 0:
            raise ValueError(f"scale must be > 0, got {scale}")
        self.net = net
        self.scale = float(scale)
        self._index = net.input_index.numpy().copy()
        self._mean = net.obs_mean.numpy().astype(np.float32)
        self._inv_std = (1.0 / net.obs_std.numpy()).astype(np.float32)
        params: list[np.ndarray] = []
        for layer in (m for m in net.shared if isinstance(m, nn.Linear)):
            params.append(layer.weight.detach().numpy().astype(np.float32).T.copy())
            params.append(layer.bias.detach().numpy().astype(np.float32).copy())
        self._mlp = NumpyMLP.from_params(params, "relu")
        z_std = net.z_std.numpy().astype(np.float64)
        self._z_mean = net.z_mean.numpy().astype(np.float64)
        self._z_scale = self.scale / z_std

    @property
    def input_dim(self) -> int | None:
        return self.net.obs_dim

    @property
    def output_dim(self) -> int:
        return self.net.latent_dim

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = (np.asarray(obs, dtype=np.float32)[:, self._index] - self._mean) * self._inv_std
        return (self._mlp(x).astype(np.float64) - self._z_mean) * self._z_scale

    def to_torch(self, obs: np.ndarray) -> torch.Tensor:
        """The same features as a torch tensor (float32), computed by the torch model."""
        with torch.no_grad():
            z = self.net.encode(torch.as_tensor(np.asarray(obs), dtype=torch.float32))
            return (z - self.net.z_mean) / self.net.z_std * self.scale

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "scale": self.scale,
            "config": self.net.config,
            "state_dict": self.net.state_dict(),
        }

    @classmethod
    def load(cls, path: str | Path, scale: float = 0.5) -> EncoderFeatures:
        """The feature map of an encoder saved with :meth:`MultiHeadRewardNet.save`."""
        return cls(MultiHeadRewardNet.load(path), scale=scale)

    def __repr__(self) -> str:
        return f"EncoderFeatures({self.net!r}, scale={self.scale})"


def encoder_features_from_dict(d: dict[str, Any]) -> EncoderFeatures:
    """Rebuild the feature map saved by :meth:`EncoderFeatures.to_dict` (registered as kind
    ``"encoder"`` in :mod:`sb3_latent_bonus.features`)."""
    return EncoderFeatures(
        MultiHeadRewardNet.from_state({"config": d["config"], "state_dict": d["state_dict"]}), d["scale"]
    )


# ------------------------------------------------------------------- training


@dataclass
class EncoderHistory:
    """Loss curves of :func:`train_encoder` (one value per epoch)."""

    train_loss: list[float] = field(default_factory=list)
    val_loss: list[float] = field(default_factory=list)
    best_epoch: int = 0
    seconds: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {
            "train_loss": self.train_loss,
            "val_loss": self.val_loss,
            "best_epoch": self.best_epoch,
            "seconds": self.seconds,
        }


def _split(n: int, val_fraction: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    perm = rng.permutation(n)
    n_val = max(1, round(n * val_fraction))
    return perm[n_val:], perm[:n_val]


def split_indices(
    dataset: PriorTaskDataset, val_fraction: float = 0.1, seed: int = 0
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The train and validation indices of each task, as :func:`train_encoder` draws them."""
    rng = np.random.default_rng(seed)
    train, val = [], []
    for log in dataset.tasks:
        tr, va = _split(log.n_steps, val_fraction, rng)
        train.append(tr)
        val.append(va)
    return train, val


def train_encoder(
    dataset: PriorTaskDataset,
    latent_dim: int = 4,
    hidden: Sequence[int] = (64, 64),
    head_hidden: int = 64,
    input_indices: Sequence[int] | None = None,
    epochs: int = 60,
    steps_per_epoch: int = 200,
    batch_size: int = 256,
    lr: float = 1e-3,
    weight_decay: float = 0.0,
    rewarded_fraction: float = 0.25,
    val_fraction: float = 0.1,
    patience: int = 10,
    seed: int = 0,
    progress: bool = False,
) -> tuple[MultiHeadRewardNet, EncoderHistory]:
    """Train a :class:`MultiHeadRewardNet` on the prior tasks of ``dataset``.

    Each optimisation step draws ``batch_size`` samples from every task and regresses each
    task's reward with its own head only (mean squared error, summed over tasks).

    Imbalance: rewards are sparse (a few percent of steps), so ``rewarded_fraction`` of each
    task's batch is drawn from its rewarded steps (oversampling); the rest uniformly. Without
    it a head can reach a low loss predicting 0 everywhere.

    A ``val_fraction`` of each task's steps is held out; training stops when the validation
    loss has not improved for ``patience`` epochs, and the best epoch's weights are kept.

    :param dataset: the prior-task logs.
    :param latent_dim: size ``p`` of ``z``.
    :param hidden: shared hidden layer sizes.
    :param head_hidden: hidden size of each head.
    :param input_indices: observation entries the encoder reads (``None``: all).
    :param epochs: most epochs.
    :param steps_per_epoch: optimisation steps per epoch.
    :param batch_size: samples per task per step.
    :param lr: Adam learning rate.
    :param weight_decay: decoupled weight decay (AdamW); 0 is plain Adam.
    :param rewarded_fraction: fraction of each batch drawn from rewarded steps.
    :param val_fraction: held-out fraction of each task's steps.
    :param patience: early-stopping patience in epochs.
    :param seed: seeds the split, sampling and initial weights.
    :param progress: show a progress bar.
    """
    if not 0 <= rewarded_fraction < 1:
        raise ValueError(f"rewarded_fraction must be in [0, 1), got {rewarded_fraction}")
    if not 0 < val_fraction < 1:
        raise ValueError(f"val_fraction must be in (0, 1), got {val_fraction}")
    if len(dataset.obs_shape) != 1:
        raise ValueError(f"train_encoder supports flat observations, got shape {dataset.obs_shape}")
    t0 = time.perf_counter()
    torch.manual_seed(seed)
    obs_dim = dataset.obs_shape[0]
    net = MultiHeadRewardNet(obs_dim, dataset.n_tasks, latent_dim, hidden, head_hidden, input_indices)
    index = net.input_index.numpy()
    train_idx, val_idx = split_indices(dataset, val_fraction, seed)
    rng = np.random.default_rng(seed + 1)
    all_train = np.concatenate([log.obs[tr][:, index] for log, tr in zip(dataset.tasks, train_idx)])
    with torch.no_grad():
        net.obs_mean.copy_(torch.as_tensor(all_train.mean(0)))
        net.obs_std.copy_(torch.as_tensor(np.maximum(all_train.std(0), 1e-3)))
    obs_t = [torch.as_tensor(log.obs) for log in dataset.tasks]
    rew_t = [torch.as_tensor(log.reward) for log in dataset.tasks]
    rewarded = [log.reward[tr] > 0 for log, tr in zip(dataset.tasks, train_idx)]
    optimizer = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=weight_decay)
    history = EncoderHistory()
    best: tuple[float, dict[str, torch.Tensor] | None] = (math.inf, None)
    bad = 0
    epoch_iter: Any = range(epochs)
    if progress:
        from tqdm.auto import tqdm

        epoch_iter = tqdm(epoch_iter, desc="encoder", unit="epoch")
    n_tasks = dataset.n_tasks

    def val_loss() -> float:
        net.eval()
        total = 0.0
        with torch.no_grad():
            for k in range(n_tasks):
                idx = torch.as_tensor(val_idx[k])
                _, pred = net(obs_t[k][idx])
                total += float(((pred[:, k] - rew_t[k][idx]) ** 2).mean())
        net.train()
        return total

    for epoch in epoch_iter:
        running = 0.0
        for _ in range(steps_per_epoch):
            batches = [
                oversample_indices(train_idx[k], rewarded[k], batch_size, rewarded_fraction, rng)
                for k in range(n_tasks)
            ]
            obs = torch.cat([obs_t[k][torch.as_tensor(b)] for k, b in enumerate(batches)])
            target = torch.cat([rew_t[k][torch.as_tensor(b)] for k, b in enumerate(batches)])
            z = net.encode(obs).view(n_tasks, batch_size, -1)
            own = net.own_heads(z).reshape(-1)
            loss = ((own - target) ** 2).mean() * n_tasks
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            running += float(loss.detach())
        history.train_loss.append(running / steps_per_epoch)
        v = val_loss()
        history.val_loss.append(v)
        if progress:
            epoch_iter.set_postfix(train=f"{history.train_loss[-1]:.4f}", val=f"{v:.4f}")
        if v < best[0] - 1e-7:
            best = (v, {k: t.clone() for k, t in net.state_dict().items()})
            history.best_epoch = epoch
            bad = 0
        else:
            bad += 1
            if bad >= patience:
                break
    if best[1] is not None:
        net.load_state_dict(best[1])
    net.eval()
    with torch.no_grad():
        z = torch.cat([net.encode(obs_t[k][torch.as_tensor(train_idx[k])]) for k in range(n_tasks)])
        net.z_mean.copy_(z.mean(0))
        net.z_std.copy_(z.std(0).clamp_min(1e-6))
    history.seconds = time.perf_counter() - t0
    net.extra = {
        "task_ids": dataset.task_ids,
        "history": history.to_dict(),
        "val_fraction": val_fraction,
        "split_seed": seed,
        "trained_with": training_environment(),
    }
    return net, history


def training_environment() -> dict[str, str | int]:
    """What decides a training's floating-point rounding besides its data and seeds: SB3's
    ``get_system_info`` (OS, Python, SB3, PyTorch, NumPy, Gymnasium versions; what SB3 saves in
    its model zips), this package's version, torch's CPU kernel level and its thread count.

    Training repeats bit for bit on one machine; on another CPU or library build its rounding
    differs from the first epoch on and grows over the epochs (the docs page *Experiments* has
    the measured case), so a saved encoder records these.
    """
    from stable_baselines3.common.utils import get_system_info

    from sb3_latent_bonus import __version__

    # str(): SB3's PyTorch entry is a TorchVersion, which weights_only loading refuses
    system = {key: str(value) for key, value in get_system_info(print_info=False)[0].items()}
    return {
        **system,
        "sb3-latent-bonus": __version__,
        "cpu_capability": str(torch.backends.cpu.get_cpu_capability()),
        "torch_threads": int(torch.get_num_threads()),
    }


def plot_history(history: EncoderHistory, path: str | Path) -> Path:
    """PNG of the train and validation loss curves."""
    from sb3_latent_bonus.plotting import pyplot, save_figure

    plt = pyplot()

    fig, ax = plt.subplots(figsize=(5, 3.2), dpi=120)
    epochs = np.arange(1, len(history.train_loss) + 1)
    ax.plot(epochs, history.train_loss, label="train")
    ax.plot(epochs, history.val_loss, label="validation")
    ax.axvline(history.best_epoch + 1, color="grey", ls=":", label="kept")
    ax.set_xlabel("epoch")
    ax.set_ylabel("reward MSE (sum over heads)")
    ax.set_yscale("log")
    ax.legend()
    ax.set_title("multi-headed reward encoder")
    return save_figure(fig, path)


def input_indices_from_spec(spec: str, obs_dim: int, factors: dict[str, list[int]] | None = None) -> list[int] | None:
    """The observation entries an encoder reads, from a short text (the CLI's ``--inputs``).

    :param spec: ``"all"`` (``None``: every entry), ``"no-NAME"`` (every entry but those of
        factor ``NAME``, e.g. ``"no-goal"``) or indices and ranges like ``"0:16,18"``.
    :param obs_dim: observation size.
    :param factors: name -> indices of the data's state factors (for ``"no-NAME"``).

    >>> input_indices_from_spec("no-goal", 6, {"goal": [4, 5]}), input_indices_from_spec("0:2,5", 6)
    ([0, 1, 2, 3], [0, 1, 5])
    """
    if spec == "all":
        return None
    if spec.startswith("no-"):
        name = spec[3:]
        if not factors or name not in factors:
            known = sorted(factors or {})
            raise ValueError(
                f"inputs={spec!r}: the logs name no factor {name!r} (their factors: {known or 'none'}); "
                "pass indices like 0:16 instead"
            )
        drop = set(factors[name])
        return [i for i in range(obs_dim) if i not in drop]
    out: list[int] = []
    for part in spec.split(","):
        try:
            if ":" in part:
                a, b = part.split(":")
                out.extend(range(int(a), int(b)))
            else:
                out.append(int(part))
        except ValueError:
            raise ValueError(f"inputs: expected 'all', 'no-NAME' or indices like 0:16,18, got {part!r}") from None
    return out

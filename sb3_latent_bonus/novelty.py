"""The novelty models a bonus can use instead of the VAE: RND and RE3, behind the same seam.

A novelty model scores features ``phi(s)``: a larger score is a rarer state. Every model has
the interface of :class:`~sb3_latent_bonus.density.VAEDensity` that
:class:`~sb3_latent_bonus.bonus.BonusModel` uses:

- ``fit(z) -> float``: learn from the rollout just collected (a loss, or ``nan``);
- ``score(z) -> ndarray``: the novelty of each row, shape ``(n,)``, float64;
- ``n_fits``, ``input_dim``, ``kind``, ``state_dict()`` / ``from_state_dict(state)``.

So a bonus is ``beta * score(phi(s)) / std`` whatever the model, fitted after every rollout by
:class:`~sb3_latent_bonus.callbacks.VAERetrainCallback`, added to the rewards before GAE, and
saved with the bonus file. Choose one by name (``density="vae" | "rnd" | "re3"``) in
:class:`~sb3_latent_bonus.bonus.BonusModel` or the wrappers, or pass an object.

- :class:`RNDNovelty` (Burda et al., 2018): a fixed random target network and a predictor
  trained to match it on the visited states; the score is the prediction error. Inputs are
  normalised by a running mean and std fitted on the observed rollouts (never on random
  pre-steps) and clipped to [-5, 5], as in the paper.
- :class:`RE3Novelty` (Seo et al., 2021): a fixed random encoder and the distance to the k-th
  nearest neighbour of each state's embedding within the scored batch (the rollout),
  ``log(1 + distance)``; k = 3 by default, as in its paper. Nothing is learnt.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.running_mean_std import RunningMeanStd

from sb3_latent_bonus.density import VAEDensity
from sb3_latent_bonus.numpy_nn import ACTIVATIONS, Adam, NumpyMLP
from sb3_latent_bonus.serialization import check_finite


def _check_int(name: str, value: Any, low: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"{name} must be an int >= {low}, got {value!r}")


def _check_input(z: np.ndarray, input_dim: int, name: str = "z") -> np.ndarray:
    z = np.asarray(z)
    if z.ndim != 2 or z.shape[1] != input_dim:
        raise ValueError(f"{name} must have shape (n, {input_dim}), got {z.shape}")
    check_finite(z, name)
    return z.astype(np.float64, copy=False)


def _tensors(arrays: list[np.ndarray]) -> list[torch.Tensor]:
    return [torch.from_numpy(np.array(a)) for a in arrays]


def _load_into(dst: list[np.ndarray], src: list[torch.Tensor], what: str) -> None:
    if len(dst) != len(src) or any(a.shape != tuple(t.shape) for a, t in zip(dst, src)):
        raise ValueError(f"{what} state does not match its config (layer shapes)")
    for a, t in zip(dst, src):
        a[...] = t.numpy()
    if not all(np.isfinite(a).all() for a in dst):
        raise ValueError(
            f"the stored {what} weights contain NaN or inf: the bonus file is corrupt (re-train or re-save it)"
        )


class RNDNovelty:
    """Random network distillation: ``score(z) = ||predictor(x) - target(x)||^2`` with ``x`` the
    normalised ``z``.

    :param input_dim: size of ``z``.
    :param output_dim: size of the target's output.
    :param hidden: hidden layer sizes of target and predictor.
    :param activation: ``"relu"``, ``"tanh"`` or ``"elu"``.
    :param lr: the predictor's Adam learning rate.
    :param epochs: passes over the rollout per ``fit`` (1: CleanRL's RND trains on a quarter of
        each rollout in 4 epochs, the same number of samples).
    :param batch_size: minibatch size of ``fit``.
    :param obs_clip: normalised inputs are clipped to ``[-obs_clip, obs_clip]``.
    :param seed: seeds both networks' initial weights and the minibatch order.
    """

    kind = "rnd"

    def __init__(
        self,
        input_dim: int,
        output_dim: int = 32,
        hidden: tuple[int, ...] = (64, 64),
        activation: str = "relu",
        lr: float = 1e-3,
        epochs: int = 1,
        batch_size: int = 256,
        obs_clip: float = 5.0,
        seed: int = 0,
    ) -> None:
        for name, value in (("input_dim", input_dim), ("output_dim", output_dim), ("epochs", epochs)):
            _check_int(name, value, 1)
        _check_int("batch_size", batch_size, 1)
        for h in hidden:
            _check_int("hidden sizes", h, 1)
        if activation not in ACTIVATIONS:
            raise ValueError(f"activation must be one of {list(ACTIVATIONS)}, got {activation!r}")
        if not lr > 0:
            raise ValueError(f"lr must be > 0, got {lr}")
        if not obs_clip > 0:
            raise ValueError(f"obs_clip must be > 0, got {obs_clip}")
        self.config: dict[str, Any] = {
            "input_dim": input_dim,
            "output_dim": output_dim,
            "hidden": list(hidden),
            "activation": activation,
            "lr": lr,
            "epochs": epochs,
            "batch_size": batch_size,
            "obs_clip": obs_clip,
            "seed": seed,
        }
        self.input_dim = input_dim
        self.epochs, self.batch_size, self.obs_clip = epochs, batch_size, obs_clip
        target_rng, predictor_rng, self._rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(3))
        sizes = [input_dim, *hidden, output_dim]
        self.target = NumpyMLP(sizes, activation, target_rng)
        self.predictor = NumpyMLP(sizes, activation, predictor_rng)
        self.optimizer = Adam(self.predictor.params, lr=lr)
        self.predictor.params = self.optimizer.params  # views of the optimizer's flat buffer
        self.obs_rms = RunningMeanStd(shape=(input_dim,))
        self.n_fits = 0

    def normalize(self, z: np.ndarray) -> np.ndarray:
        """``z`` standardised by the running mean and std of the fitted rollouts, clipped."""
        x = (z - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + 1e-8)
        return np.clip(x, -self.obs_clip, self.obs_clip)

    def loss_and_grads(self, x: np.ndarray, y: np.ndarray) -> tuple[float, list[np.ndarray]]:
        """Mean squared prediction error of a normalised batch ``x`` against the target's ``y``
        and its gradient with respect to the predictor's parameters."""
        pred, cache = self.predictor.forward(x)
        diff = pred - y
        grads, _ = self.predictor.backward(cache, 2.0 * diff / len(x))
        return float((diff * diff).sum(1).mean()), grads

    def fit(self, z: np.ndarray, epochs: int | None = None) -> float:
        """Update the input normaliser with ``z``, then train the predictor on it.

        :return: the mean prediction error of the last epoch.
        """
        z = _check_input(z, self.input_dim)
        if len(z) == 0:
            raise ValueError("fit needs at least one latent, got an empty array")
        self.obs_rms.update(z)
        x = self.normalize(z)
        y = self.target(x)
        last = math.nan
        for _ in range(epochs or self.epochs):
            perm = self._rng.permutation(len(x))
            total = 0.0
            for start in range(0, len(x), self.batch_size):
                idx = perm[start : start + self.batch_size]
                loss, grads = self.loss_and_grads(x[idx], y[idx])
                self.optimizer.step(grads)
                total += loss * len(idx)
            last = total / len(x)
        self.n_fits += 1
        return last

    def score(self, z: np.ndarray) -> np.ndarray:
        """The prediction error of each row of ``z``, shape ``(n,)``."""
        x = self.normalize(_check_input(z, self.input_dim))
        diff = self.predictor(x) - self.target(x)
        return np.asarray((diff * diff).sum(1))

    def state_dict(self) -> dict[str, Any]:
        """Both networks, the optimizer, the normaliser and the generator as tensors and plain values."""
        return {
            "config": dict(self.config),
            "target": _tensors(self.target.params),
            "predictor": _tensors(self.predictor.params),
            "adam": self.optimizer.state_dict(),
            "obs_rms": {
                "mean": torch.from_numpy(np.array(self.obs_rms.mean)),
                "var": torch.from_numpy(np.array(self.obs_rms.var)),
                "count": float(self.obs_rms.count),
            },
            "n_fits": self.n_fits,
            "rng": self._rng.bit_generator.state,
        }

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> RNDNovelty:
        """Rebuild a model saved by :meth:`state_dict`."""
        config = dict(state["config"])
        config["hidden"] = tuple(config["hidden"])
        model = cls(**config)
        _load_into(model.target.params, state["target"], "RND target")
        _load_into(model.predictor.params, state["predictor"], "RND predictor")
        model.optimizer.load_state_dict(state["adam"])
        model.obs_rms.mean = state["obs_rms"]["mean"].numpy().copy()
        model.obs_rms.var = state["obs_rms"]["var"].numpy().copy()
        model.obs_rms.count = float(state["obs_rms"]["count"])
        model.n_fits = int(state["n_fits"])
        model._rng.bit_generator.state = state["rng"]
        return model

    def __repr__(self) -> str:
        c = self.config
        return (
            f"RNDNovelty(input_dim={c['input_dim']}, output_dim={c['output_dim']}, hidden={tuple(c['hidden'])}, "
            f"n_fits={self.n_fits})"
        )


def kth_neighbour_distances(y: np.ndarray, k: int, chunk: int = 2048) -> np.ndarray:
    """Euclidean distance from each row of ``y`` to its ``k``-th nearest other row, float64 of
    float32 arithmetic (torch's ``cdist`` and ``topk``), ``chunk`` rows at a time (memory
    ``chunk * n``).

    >>> kth_neighbour_distances(np.array([[0.0], [1.0], [3.0]]), k=1).tolist()
    [1.0, 1.0, 2.0]
    """
    n = len(y)
    if n <= k:
        raise ValueError(f"the k-th nearest neighbour needs more than k={k} rows, got {n}")
    x = torch.from_numpy(np.ascontiguousarray(y, dtype=np.float32))
    out = np.empty(n)
    with torch.no_grad():
        for start in range(0, n, chunk):
            d = torch.cdist(x[start : start + chunk], x)
            rows = torch.arange(len(d))
            d[rows, start + rows] = float("inf")  # a row is not its own neighbour
            out[start : start + len(d)] = torch.topk(d, k, dim=1, largest=False).values[:, -1].numpy()
    return out


class RE3Novelty:
    """Random encoders for efficient exploration: ``score(z) = log(1 + d_k(e(z)))`` with ``e`` a
    fixed random MLP and ``d_k`` the distance to the k-th nearest neighbour among the rows
    scored together (the rollout: RE3 is a within-batch entropy estimate).

    It scores whole rollouts, so use it through
    :class:`~sb3_latent_bonus.wrappers.VecLatentEntropyBonus` with
    :class:`~sb3_latent_bonus.callbacks.VAERetrainCallback` on an on-policy algorithm; a batch
    of at most ``k`` rows (per-step scoring) is refused.

    :param input_dim: size of ``z``.
    :param embedding_dim: size of the random embedding.
    :param hidden: hidden layer sizes of the random encoder.
    :param activation: ``"relu"``, ``"tanh"`` or ``"elu"``.
    :param k: which neighbour (3, as in the paper).
    :param seed: seeds the encoder's weights.
    """

    kind = "re3"

    def __init__(
        self,
        input_dim: int,
        embedding_dim: int = 32,
        hidden: tuple[int, ...] = (64,),
        activation: str = "relu",
        k: int = 3,
        seed: int = 0,
    ) -> None:
        _check_int("input_dim", input_dim, 1)
        _check_int("embedding_dim", embedding_dim, 1)
        _check_int("k", k, 1)
        for h in hidden:
            _check_int("hidden sizes", h, 1)
        if activation not in ACTIVATIONS:
            raise ValueError(f"activation must be one of {list(ACTIVATIONS)}, got {activation!r}")
        self.config: dict[str, Any] = {
            "input_dim": input_dim,
            "embedding_dim": embedding_dim,
            "hidden": list(hidden),
            "activation": activation,
            "k": k,
            "seed": seed,
        }
        self.input_dim, self.k = input_dim, k
        self.encoder = NumpyMLP([input_dim, *hidden, embedding_dim], activation, np.random.default_rng(seed))
        self.n_fits = 0
        self._last: tuple[np.ndarray, np.ndarray] | None = None  # the last batch scored and its scores

    def fit(self, z: np.ndarray, epochs: int | None = None) -> float:
        """Nothing to learn (the encoder is fixed); counts the rollout. Returns ``nan``."""
        if len(_check_input(z, self.input_dim)) == 0:
            raise ValueError("fit needs at least one latent, got an empty array")
        self.n_fits += 1
        return math.nan

    def score(self, z: np.ndarray) -> np.ndarray:
        """``log(1 + distance to the k-th nearest neighbour)`` of each row's embedding among the
        rows of ``z``."""
        z = _check_input(z, self.input_dim)
        last = self._last
        if last is not None and last[0].shape == z.shape and np.array_equal(last[0], z):
            return last[1].copy()  # the refit's normaliser asks again for the rollout just scored
        if len(z) <= self.k:
            raise ValueError(
                f"RE3 scores each state against the others of its rollout and needs more than k={self.k} "
                f"rows, got {len(z)}: use VecLatentEntropyBonus with VAERetrainCallback on an on-policy "
                "algorithm (rollout scoring), not per-step scoring"
            )
        scores = np.log1p(kth_neighbour_distances(self.encoder(z), self.k))
        self._last = (z.copy(), scores.copy())
        return scores

    def state_dict(self) -> dict[str, Any]:
        """The encoder's weights and plain values."""
        return {"config": dict(self.config), "encoder": _tensors(self.encoder.params), "n_fits": self.n_fits}

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> RE3Novelty:
        """Rebuild a model saved by :meth:`state_dict`."""
        config = dict(state["config"])
        config["hidden"] = tuple(config["hidden"])
        model = cls(**config)
        _load_into(model.encoder.params, state["encoder"], "RE3 encoder")
        model.n_fits = int(state["n_fits"])
        return model

    def __repr__(self) -> str:
        c = self.config
        return f"RE3Novelty(input_dim={c['input_dim']}, embedding_dim={c['embedding_dim']}, k={c['k']})"


#: name -> class of the novelty models a bonus can use (``density=NAME``).
NOVELTY_MODELS: dict[str, Any] = {"vae": VAEDensity, "rnd": RNDNovelty, "re3": RE3Novelty}


def make_novelty_model(kind: str, input_dim: int, **kwargs: Any) -> Any:
    """A novelty model of ``kind`` (a name of :data:`NOVELTY_MODELS`) over inputs of ``input_dim``."""
    if kind not in NOVELTY_MODELS:
        raise ValueError(f"density must be one of {list(NOVELTY_MODELS)} or a model object, got {kind!r}")
    try:
        return NOVELTY_MODELS[kind](input_dim, **kwargs)
    except TypeError as exc:
        raise ValueError(f"density_kwargs do not fit density={kind!r}: {exc}") from None


def novelty_model_from_state_dict(state: dict[str, Any], kind: str = "vae") -> Any:
    """Rebuild a model of ``kind`` from its ``state_dict``."""
    if kind not in NOVELTY_MODELS:
        raise ValueError(f"stored density kind must be one of {list(NOVELTY_MODELS)}, got {kind!r}")
    return NOVELTY_MODELS[kind].from_state_dict(state)

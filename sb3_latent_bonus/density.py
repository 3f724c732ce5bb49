"""Density models over latents: a VAE whose negative ELBO estimates :math:`-\\log p(z)`."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch

from sb3_latent_bonus.numpy_nn import ACTIVATIONS, Adam, NumpyMLP
from sb3_latent_bonus.serialization import check_finite

_LOG_2PI = math.log(2.0 * math.pi)
_LOGVAR_MIN, _LOGVAR_MAX = -12.0, 8.0


class VAEDensity:
    """A variational autoencoder over latents ``z``; ``neg_elbo(z)`` estimates :math:`-\\log p(z)`.

    As in the paper (Section 4.2 and Appendix A), the exploration bonus of a state is the
    negative evidence lower bound of its latent under a VAE fitted on recent latents: rare
    latents are poorly reconstructed and far from the prior, so they get a large bonus.

    The encoder maps ``z`` (size ``input_dim``) through ``hidden`` units to a diagonal Gaussian
    over a code of size ``latent_dim``; the decoder maps a code back to the mean of a Gaussian
    over ``z`` with a fixed standard deviation ``decoder_std`` (or a learned one). Defaults:
    32-32 ReLU, code size 2, ``decoder_std=0.05``, 3 epochs per refit, Adam at 1e-3, batch 256
    (why these: the docs page "The latent bonus"). The network runs in NumPy (see
    :mod:`sb3_latent_bonus.numpy_nn`). ``fit`` is warm-started: each call continues from the
    weights and optimizer state of the last (the first author's best variant: refit on the
    latest batch only, never re-initialised).

    :param input_dim: size of ``z``.
    :param latent_dim: size of the VAE's code.
    :param hidden: hidden layer sizes of encoder and decoder.
    :param activation: ``"relu"``, ``"tanh"`` or ``"elu"``.
    :param decoder_std: fixed standard deviation of the decoder; ``None`` learns one per dim.
    :param lr: Adam learning rate.
    :param epochs: passes over the data per ``fit`` call.
    :param batch_size: minibatch size of ``fit``.
    :param n_samples: samples per ``neg_elbo`` estimate: 0 (default) evaluates the ELBO at the
        posterior mean (deterministic, lowest variance); 1 is the usual single-sample ELBO;
        k > 1 the tighter k-sample importance-weighted bound (Burda et al., 2016).
    :param seed: seeds the initial weights and the sampling noise.
    """

    #: the name of this model in :data:`~sb3_latent_bonus.novelty.NOVELTY_MODELS`.
    kind = "vae"

    def __init__(
        self,
        input_dim: int,
        latent_dim: int = 2,
        hidden: tuple[int, ...] = (32, 32),
        activation: str = "relu",
        decoder_std: float | None = 0.05,
        lr: float = 1e-3,
        epochs: int = 3,
        batch_size: int = 256,
        n_samples: int = 0,
        seed: int = 0,
    ) -> None:
        for name, value, low in (("input_dim", input_dim, 1), ("latent_dim", latent_dim, 1), ("epochs", epochs, 1)):
            if not isinstance(value, int) or value < low:
                raise ValueError(f"{name} must be an int >= {low}, got {value!r}")
        if not isinstance(batch_size, int) or batch_size < 1:
            raise ValueError(f"batch_size must be an int >= 1, got {batch_size!r}")
        if not isinstance(n_samples, int) or n_samples < 0:
            raise ValueError(f"n_samples must be an int >= 0, got {n_samples!r}")
        if activation not in ACTIVATIONS:
            raise ValueError(f"activation must be one of {list(ACTIVATIONS)}, got {activation!r}")
        if decoder_std is not None and not decoder_std > 0:
            raise ValueError(f"decoder_std must be > 0 or None (learned), got {decoder_std}")
        if not lr > 0:
            raise ValueError(f"lr must be > 0, got {lr}")
        self.config: dict[str, Any] = {
            "input_dim": input_dim,
            "latent_dim": latent_dim,
            "hidden": list(hidden),
            "activation": activation,
            "decoder_std": decoder_std,
            "lr": lr,
            "epochs": epochs,
            "batch_size": batch_size,
            "n_samples": n_samples,
            "seed": seed,
        }
        self.input_dim = input_dim
        self.latent_dim = latent_dim
        self.epochs = epochs
        self.batch_size = batch_size
        self.n_samples = n_samples
        init_rng, self._rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
        self.encoder = NumpyMLP([input_dim, *hidden, 2 * latent_dim], activation, init_rng)
        self.decoder = NumpyMLP([latent_dim, *hidden, input_dim], activation, init_rng)
        self.learn_std = decoder_std is None
        self.log_std = np.full(input_dim, math.log(decoder_std if decoder_std is not None else 0.1))
        params = [*self.encoder.params, *self.decoder.params, self.log_std]
        self.optimizer = Adam(params, lr=lr)
        # From here on the networks' arrays are views of the optimizer's flat buffer.
        n_enc = len(self.encoder.params)
        self.encoder.params = self.optimizer.params[:n_enc]
        self.decoder.params = self.optimizer.params[n_enc:-1]
        self.log_std = self.optimizer.params[-1]
        self.n_fits = 0

    # ------------------------------------------------------------------ fit

    def _log_likelihood(self, z: np.ndarray, recon: np.ndarray) -> np.ndarray:
        """``log N(z; recon, diag(exp(log_std))^2)`` over the last axis."""
        r = (z - recon) * np.exp(-self.log_std)
        return -0.5 * (r * r).sum(-1) - self.log_std.sum() - 0.5 * self.input_dim * _LOG_2PI

    def _neg_elbo(
        self, z: np.ndarray, eps: np.ndarray | None, keep: bool = False
    ) -> tuple[np.ndarray, tuple[Any, ...]]:
        """The one definition of the negative ELBO: ``-log p(z | h) + KL(q(h | z) || N(0, I))``
        per sample, with ``h = mu + std * eps`` (``eps=None``: the posterior mean ``h = mu``).
        With ``keep`` it also returns what :meth:`loss_and_grads` needs."""
        d = self.latent_dim
        if keep:
            stats, enc_cache = self.encoder.forward(z)
        else:
            stats, enc_cache = self.encoder(z), None
        mu, raw_lv = stats[:, :d], stats[:, d:]
        logvar = np.clip(raw_lv, _LOGVAR_MIN, _LOGVAR_MAX)
        std = np.exp(0.5 * logvar)
        h = mu if eps is None else mu + std * eps
        if keep:
            recon, dec_cache = self.decoder.forward(h)
        else:
            recon, dec_cache = self.decoder(h), None
        kl = 0.5 * (mu * mu + np.exp(logvar) - 1.0 - logvar).sum(1)
        value = -self._log_likelihood(z, recon) + kl
        return value, (enc_cache, dec_cache, mu, raw_lv, logvar, std, recon)

    def loss_and_grads(self, z: np.ndarray, eps: np.ndarray) -> tuple[float, list[np.ndarray]]:
        """Mean negative ELBO of a batch with reparameterisation noise ``eps`` and its gradient
        with respect to the optimizer's parameters: encoder, decoder, then ``log_std`` (zero
        when the decoder's standard deviation is fixed)."""
        n = len(z)
        values, (enc_cache, dec_cache, mu, raw_lv, logvar, std, recon) = self._neg_elbo(z, eps, keep=True)
        inv_var = np.exp(-2.0 * self.log_std)
        r = z - recon
        dec_grads, dh = self.decoder.backward(dec_cache, -(r * inv_var) / n)
        dmu = dh + mu / n
        inside = (raw_lv > _LOGVAR_MIN) & (raw_lv < _LOGVAR_MAX)
        dlv = (dh * eps * 0.5 * std + 0.5 * (np.exp(logvar) - 1.0) / n) * inside
        enc_grads, _ = self.encoder.backward(enc_cache, np.concatenate([dmu, dlv], axis=1))
        grads = [*enc_grads, *dec_grads]
        grads.append((n - (r * r * inv_var).sum(0)) / n if self.learn_std else np.zeros(self.input_dim))
        return float(values.mean()), grads

    def fit(self, z: np.ndarray, epochs: int | None = None) -> float:
        """Continue training on ``z`` (shape ``(n, input_dim)``) for ``epochs`` passes.

        :return: the mean training loss (negative ELBO) of the last epoch.
        """
        z = self._check(z, "z").astype(np.float64, copy=False)
        n = len(z)
        if n == 0:
            raise ValueError("fit needs at least one latent, got an empty array")
        last = float("nan")
        for _ in range(epochs or self.epochs):
            perm = self._rng.permutation(n)
            total = 0.0
            for start in range(0, n, self.batch_size):
                batch = z[perm[start : start + self.batch_size]]
                eps = self._rng.standard_normal((len(batch), self.latent_dim))
                loss, grads = self.loss_and_grads(batch, eps)
                self.optimizer.step(grads)
                total += loss * len(batch)
            last = total / n
        self.n_fits += 1
        return last

    # ---------------------------------------------------------------- score

    def neg_elbo(self, z: np.ndarray) -> np.ndarray:
        """Per-sample negative ELBO of ``z`` (shape ``(n, input_dim)``): the estimate of
        :math:`-\\log p(z)`, in nats, float64, shape ``(n,)``."""
        z = self._check(z, "z").astype(np.float64, copy=False)
        if self.n_samples == 0:
            return self._neg_elbo(z, None)[0]
        # k > 0: the k-sample importance-weighted bound (k = 1 is the single-sample ELBO).
        d, k = self.latent_dim, self.n_samples
        stats = self.encoder(z)
        mu, logvar = stats[:, :d], np.clip(stats[:, d:], _LOGVAR_MIN, _LOGVAR_MAX)
        std = np.exp(0.5 * logvar)
        eps = self._rng.standard_normal((k, *mu.shape))
        h = mu[None] + std[None] * eps  # (k, n, d)
        recon = self.decoder(h.reshape(-1, d)).reshape(k, len(z), -1)
        log_pz_h = self._log_likelihood(z[None], recon)
        log_ph = -0.5 * (h**2).sum(-1) - 0.5 * d * _LOG_2PI
        log_qh = -0.5 * (eps**2).sum(-1) - np.log(std).sum(-1)[None] - 0.5 * d * _LOG_2PI
        log_w = log_pz_h + log_ph - log_qh  # (k, n)
        m = log_w.max(0)
        return np.asarray(-(m + np.log(np.exp(log_w - m[None]).mean(0))))

    def score(self, z: np.ndarray) -> np.ndarray:
        """The novelty of each row of ``z``: :meth:`neg_elbo` (the interface every novelty model
        of :mod:`sb3_latent_bonus.novelty` shares)."""
        return self.neg_elbo(z)

    def _check(self, z: np.ndarray, name: str) -> np.ndarray:
        z = np.asarray(z)
        if z.ndim != 2 or z.shape[1] != self.input_dim:
            raise ValueError(f"{name} must have shape (n, {self.input_dim}), got {z.shape}")
        check_finite(z, name)
        return z

    # ---------------------------------------------------------- save/load

    def state_dict(self) -> dict[str, Any]:
        """Weights, optimizer and generator state as tensors and plain values (loads with
        ``torch.load(weights_only=True)``)."""

        def tensors(arrays: list[np.ndarray]) -> list[torch.Tensor]:
            return [torch.from_numpy(np.array(a)) for a in arrays]

        return {
            "config": dict(self.config),
            "encoder": tensors(self.encoder.params),
            "decoder": tensors(self.decoder.params),
            "log_std": torch.from_numpy(self.log_std.copy()),
            "adam": self.optimizer.state_dict(),
            "n_fits": self.n_fits,
            "rng": self._rng.bit_generator.state,
        }

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> VAEDensity:
        """Rebuild a density saved by :meth:`state_dict`."""
        config = dict(state["config"])
        config["hidden"] = tuple(config["hidden"])
        vae = cls(**config)
        for dst, src in ((vae.encoder.params, state["encoder"]), (vae.decoder.params, state["decoder"])):
            if len(dst) != len(src):
                raise ValueError("VAE state does not match its config (layer count)")
            for a, t in zip(dst, src):
                a[...] = t.numpy()
        vae.log_std[...] = state["log_std"].numpy()
        if not all(np.isfinite(a).all() for a in (*vae.encoder.params, *vae.decoder.params, vae.log_std)):
            raise ValueError(
                "the stored VAE weights contain NaN or inf: the bonus file is corrupt (re-train or re-save it)"
            )
        vae.optimizer.load_state_dict(state["adam"])
        vae.n_fits = int(state["n_fits"])
        vae._rng.bit_generator.state = state["rng"]
        return vae

    def __repr__(self) -> str:
        c = self.config
        return (
            f"VAEDensity(input_dim={c['input_dim']}, latent_dim={c['latent_dim']}, hidden={tuple(c['hidden'])}, "
            f"decoder_std={c['decoder_std']}, n_samples={c['n_samples']}, n_fits={self.n_fits})"
        )

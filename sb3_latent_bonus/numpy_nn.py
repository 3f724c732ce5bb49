"""Small MLPs in NumPy: forward, backward and Adam.

The bonus is scored every env step on a handful of rows and the VAE is refit after every
rollout on a few thousand; at these sizes torch's per-call overhead costs several times the
arithmetic, so the density model runs in NumPy (float64). Gradients are checked against torch's
autograd in the tests.
"""

from __future__ import annotations

import itertools
from contextlib import AbstractContextManager
from typing import Any

import numpy as np

ACTIVATIONS = ("relu", "tanh", "elu")

_BLAS_CONTROLLER: Any = None


def single_blas_thread() -> AbstractContextManager[Any]:
    """A context in which NumPy's BLAS (OpenBLAS, MKL, ...) runs on one thread.

    At this module's sizes (a few thousand rows of 32 units) a multi-threaded matrix product is
    no faster, and its worker threads, which spin while they wait, take the cores of whatever
    else runs: two training runs on two cores refit their VAE about twice as slowly. The
    results are the same bit for bit (each output element is summed in the same order). Uses
    ``threadpoolctl``; the previous thread counts come back on exit. About 10 us per use.
    """
    global _BLAS_CONTROLLER
    if _BLAS_CONTROLLER is None:
        from threadpoolctl import ThreadpoolController

        _BLAS_CONTROLLER = ThreadpoolController()  # scans the loaded libraries once (ms)
    return _BLAS_CONTROLLER.limit(limits=1, user_api="blas")


class NumpyMLP:
    """Linear layers with an activation between them (none after the last).

    Weights are initialised as torch's ``nn.Linear``: ``U(-1/sqrt(fan_in), 1/sqrt(fan_in))``.

    :param sizes: layer sizes, input first.
    :param activation: ``"relu"``, ``"tanh"`` or ``"elu"``.
    :param rng: the generator for the initial weights.
    """

    def __init__(self, sizes: list[int], activation: str, rng: np.random.Generator) -> None:
        if activation not in ACTIVATIONS:
            raise ValueError(f"activation must be one of {ACTIVATIONS}, got {activation!r}")
        self.activation = activation
        self.params: list[np.ndarray] = []
        for fan_in, fan_out in itertools.pairwise(sizes):
            bound = 1.0 / np.sqrt(fan_in)
            self.params.append(rng.uniform(-bound, bound, size=(fan_in, fan_out)))
            self.params.append(rng.uniform(-bound, bound, size=fan_out))

    @classmethod
    def from_params(cls, params: list[np.ndarray], activation: str) -> NumpyMLP:
        """An MLP with the given ``[W_0, b_0, W_1, b_1, ...]`` (``W`` of shape ``(in, out)``)."""
        net = cls([1, 1], activation, np.random.default_rng(0))
        net.params = list(params)
        return net

    @property
    def n_layers(self) -> int:
        return len(self.params) // 2

    def _act(self, x: np.ndarray) -> np.ndarray:
        if self.activation == "relu":
            return np.maximum(x, 0.0)
        if self.activation == "tanh":
            return np.tanh(x)
        return np.where(x > 0, x, np.expm1(np.minimum(x, 0.0)))

    def _act_grad(self, pre: np.ndarray, post: np.ndarray) -> np.ndarray:
        if self.activation == "relu":
            return (pre > 0).astype(pre.dtype)
        if self.activation == "tanh":
            return 1.0 - post * post
        return np.where(pre > 0, 1.0, post + 1.0)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Forward pass without keeping intermediate values."""
        p = self.params
        last = self.n_layers - 1
        for i in range(self.n_layers):
            x = x @ p[2 * i] + p[2 * i + 1]
            if i < last:
                x = self._act(x)
        return x

    def forward(self, x: np.ndarray) -> tuple[np.ndarray, list[Any]]:
        """Forward pass; returns the output and what :meth:`backward` needs."""
        p = self.params
        cache: list[Any] = []
        last = self.n_layers - 1
        for i in range(self.n_layers):
            inp = x
            pre = x @ p[2 * i] + p[2 * i + 1]
            if i < last:
                x = self._act(pre)
                cache.append((inp, pre, x))
            else:
                x = pre
                cache.append((inp, None, None))
        return x, cache

    def backward(self, cache: list[Any], grad_out: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
        """Gradients of the parameters (in ``params`` order) and of the input."""
        p = self.params
        grads: list[np.ndarray] = [np.empty(0)] * len(p)
        g = grad_out
        for i in reversed(range(self.n_layers)):
            inp, pre, post = cache[i]
            if pre is not None:
                g = g * self._act_grad(pre, post)
            grads[2 * i] = inp.T @ g
            grads[2 * i + 1] = g.sum(0)
            g = g @ p[2 * i].T
        return grads, g


class Adam:
    """Adam (Kingma and Ba, 2015) over a list of NumPy arrays, updated in place.

    The arrays are re-seated as views of one flat buffer, so an update is a handful of NumPy
    calls however many arrays there are; callers keep using the arrays in ``params``.

    :param params: the arrays to update (replaced, in the list, by views of the flat buffer).
    :param lr: learning rate.
    :param betas: decay rates of the first and second moment estimates.
    """

    def __init__(self, params: list[np.ndarray], lr: float = 1e-3, betas: tuple[float, float] = (0.9, 0.999)) -> None:
        self.flat = np.concatenate([q.ravel() for q in params]).astype(np.float64)
        self.params: list[np.ndarray] = []
        offset = 0
        for q in params:
            self.params.append(self.flat[offset : offset + q.size].reshape(q.shape))
            offset += q.size
        self.lr = lr
        self.betas = betas
        self.eps = 1e-8
        self.t = 0
        self.m = np.zeros_like(self.flat)
        self.v = np.zeros_like(self.flat)

    def state_dict(self) -> dict[str, Any]:
        """The step count and moment estimates (tensors: loads with ``weights_only=True``)."""
        import torch

        return {"t": self.t, "m": torch.from_numpy(self.m.copy()), "v": torch.from_numpy(self.v.copy())}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`state_dict` returned."""
        self.t = int(state["t"])
        self.m[...] = state["m"].numpy()
        self.v[...] = state["v"].numpy()

    def step(self, grads: list[np.ndarray]) -> None:
        """Apply one update with ``grads`` (same order and shapes as ``params``)."""
        g = np.concatenate([x.ravel() for x in grads])
        self.t += 1
        b1, b2 = self.betas
        m, v = self.m, self.v
        m *= b1
        m += (1.0 - b1) * g
        v *= b2
        v += (1.0 - b2) * (g * g)
        denom = np.sqrt(v / (1.0 - b2**self.t))
        denom += self.eps
        self.flat -= (self.lr / (1.0 - b1**self.t)) * m / denom

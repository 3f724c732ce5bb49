"""Feature maps phi(s): the part of the state whose rarity the bonus rewards.

The paper's methods differ only in phi: the learned encoder (ours, ``z = h_shared(s)``), a
fixed slice of the state (the oracle, ``o_0``) and the identity (the full-state baseline).
"""

from __future__ import annotations

import importlib
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

#: A batch of observations as the bonus sees it: an array ``(n, *shape)``, or for a ``Dict``
#: observation space a dict of such arrays, one per key (as SB3's VecEnvs return them).
ObsBatch = np.ndarray | dict[str, np.ndarray]


def map_batch(fn: Callable[[np.ndarray], np.ndarray], batch: Any) -> Any:
    """``fn`` applied to the array, or to every array of a dict batch."""
    if isinstance(batch, dict):
        return {key: fn(value) for key, value in batch.items()}
    return fn(batch)


def batch_rows(batch: Any) -> int:
    """Number of observations in a batch (the first dimension)."""
    if isinstance(batch, dict):
        return len(next(iter(batch.values()))) if batch else 0
    return len(batch)


def set_batch_row(batch: Any, i: int, row: Any) -> None:
    """Put the single observation ``row`` at index ``i`` of ``batch``, in place."""
    if isinstance(batch, dict):
        for key, value in batch.items():
            value[i] = row[key]
    else:
        batch[i] = row


def stack_batches(batches: Sequence[Any]) -> Any:
    """Stack equal-sized batches along a new first axis (``(len(batches), n, ...)``)."""
    if batches and isinstance(batches[0], dict):
        return {key: np.stack([b[key] for b in batches]) for key in batches[0]}
    return np.stack(batches)


class FeatureMap(ABC):
    """Maps a batch of raw observations ``(n, obs_dim)`` to features ``(n, output_dim)``.

    A map written for image (multi-dimensional ``Box``) or ``Dict`` observations accepts their
    space in :meth:`check_observation_space`; its ``__call__`` then gets whole observations
    ``(n, *shape)``, or for a ``Dict`` space a dict of such arrays, one per key.
    """

    #: name used in saved files, to rebuild the map with :func:`feature_map_from_dict`.
    kind: str = ""

    @property
    @abstractmethod
    def output_dim(self) -> int:
        """Size of a feature vector."""

    @abstractmethod
    def __call__(self, obs: Any) -> np.ndarray:
        """Features of a batch of observations (:data:`ObsBatch`), float64 NumPy ``(n, output_dim)``."""

    def check_observation_space(self, space: spaces.Space) -> None:
        """Raise ``ValueError`` if this map cannot read observations of ``space``.

        The default accepts flat ``Box`` spaces of the size :meth:`input_dim` expects.
        """
        if isinstance(space, spaces.Dict):
            raise ValueError(
                f"{type(self).__name__} reads array observations, got {space}; flatten a Dict space first "
                "(gymnasium.wrappers.FlattenObservation) and pick its parts with encoder=[indices], or pass "
                "encoder=YourFeatureMap(): a sb3_latent_bonus.FeatureMap subclass whose check_observation_space "
                "accepts the Dict space and whose __call__ reads a dict of batched arrays"
            )
        if not isinstance(space, spaces.Box) or len(space.shape) != 1:
            raise ValueError(
                f"{type(self).__name__} supports flat Box observation spaces only, got {space}; image (or "
                "other multi-dimensional Box) observations need a FeatureMap written for them: subclass "
                "sb3_latent_bonus.FeatureMap, accept the space in check_observation_space, and pass "
                "encoder=YourFeatureMap()"
            )
        needed = self.input_dim
        if needed is not None and space.shape[0] != needed:
            raise ValueError(
                f"{type(self).__name__} was built for observations of size {needed}, but the env's "
                f"observations have size {space.shape[0]}; build the feature map for this env"
            )

    @property
    def input_dim(self) -> int | None:
        """Observation size this map needs, or ``None`` if any size works."""
        return None

    @abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """Everything needed to rebuild the map: tensors and plain values only."""


class IdentityFeatures(FeatureMap):
    """phi(s) = s: the paper's full-state baseline.

    :param obs_dim: observation size, or ``None`` to accept any (fixed at the first call).
    """

    kind = "identity"

    def __init__(self, obs_dim: int | None = None) -> None:
        self._dim = obs_dim

    @property
    def input_dim(self) -> int | None:
        return self._dim

    @property
    def output_dim(self) -> int:
        if self._dim is None:
            raise ValueError("IdentityFeatures has no size until it sees an observation space; pass obs_dim")
        return self._dim

    def check_observation_space(self, space: spaces.Space) -> None:
        if self._dim is None and isinstance(space, spaces.Box) and len(space.shape) == 1:
            self._dim = int(space.shape[0])
        super().check_observation_space(space)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(obs, dtype=np.float64).reshape(len(obs), -1)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "obs_dim": self._dim}

    def __repr__(self) -> str:
        return f"IdentityFeatures(obs_dim={self._dim})"


class SliceFeatures(FeatureMap):
    """phi(s) = s[indices]: a fixed part of the state, e.g. the paper's oracle ``o_0``.

    :param indices: a ``slice`` or a sequence of observation indices.
    :param obs_dim: observation size it applies to (checked at wrap time), or ``None``.

    >>> SliceFeatures(slice(0, 2))(np.array([[1.0, 2.0, 3.0]]))
    array([[1., 2.]])
    """

    kind = "slice"

    def __init__(self, indices: slice | Sequence[int], obs_dim: int | None = None) -> None:
        if isinstance(indices, slice):
            if indices.stop is None:
                raise ValueError("indices: a slice needs an explicit stop, e.g. slice(0, 2)")
            idx = list(range(*indices.indices(indices.stop)))
        else:
            idx = [int(i) for i in indices]
        if not idx or min(idx) < 0:
            raise ValueError(f"indices must name at least one non-negative observation index, got {indices}")
        self.indices = np.asarray(idx, dtype=np.int64)
        self._obs_dim = obs_dim

    @property
    def input_dim(self) -> int | None:
        return self._obs_dim

    @property
    def output_dim(self) -> int:
        return len(self.indices)

    def check_observation_space(self, space: spaces.Space) -> None:
        super().check_observation_space(space)
        assert isinstance(space, spaces.Box)
        if int(self.indices.max()) >= space.shape[0]:
            raise ValueError(
                f"SliceFeatures indices go up to {int(self.indices.max())} but observations have size {space.shape[0]}"
            )

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(obs, dtype=np.float64).reshape(len(obs), -1)[:, self.indices]

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "indices": self.indices.tolist(), "obs_dim": self._obs_dim}

    def __repr__(self) -> str:
        return f"SliceFeatures(indices={self.indices.tolist()})"


#: kind -> how to rebuild it from :meth:`FeatureMap.to_dict`: a callable, or a
#: ``"module:function"`` string imported on first use (so that loading a saved bonus in a
#: fresh process finds the encoder's kind without anyone having imported the encoder first).
_FEATURE_MAPS: dict[str, Callable[[dict[str, Any]], FeatureMap] | str] = {
    "identity": lambda d: IdentityFeatures(d.get("obs_dim")),
    "slice": lambda d: SliceFeatures(d["indices"], d.get("obs_dim")),
    "encoder": "sb3_latent_bonus.encoder:encoder_features_from_dict",
}


def register_feature_map(kind: str, from_dict: Callable[[dict[str, Any]], FeatureMap] | str) -> None:
    """Register how to rebuild a feature map of ``kind`` from its :meth:`FeatureMap.to_dict`.

    :param kind: the map's :attr:`FeatureMap.kind`.
    :param from_dict: a callable, or a ``"module:function"`` string imported when a file of that
        kind is first loaded (register your own maps this way to load them in fresh processes).
    """
    _FEATURE_MAPS[kind] = from_dict


def feature_map_from_dict(d: dict[str, Any]) -> FeatureMap:
    """Rebuild a feature map saved with :meth:`FeatureMap.to_dict`."""
    kind = d.get("kind")
    if kind not in _FEATURE_MAPS:
        raise ValueError(
            f"unknown feature map kind {kind!r}; known: {sorted(_FEATURE_MAPS)} "
            "(register your own with sb3_latent_bonus.features.register_feature_map)"
        )
    factory = _FEATURE_MAPS[kind]
    if isinstance(factory, str):
        module, _, name = factory.partition(":")
        loaded: Callable[[dict[str, Any]], FeatureMap] = getattr(importlib.import_module(module), name)
        _FEATURE_MAPS[kind] = factory = loaded
    return factory(d)

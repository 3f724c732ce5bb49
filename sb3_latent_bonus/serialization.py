"""Stored files: a format version in every file, and loading that never unpickles code.

Every file the package writes is a ``torch.save`` of a dict of tensors and plain Python values
(numbers, strings, lists, dicts), read back with ``torch.load(weights_only=True)``, which
refuses anything else; or NumPy ``.npz`` arrays with a JSON manifest (prior-task logs).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import torch


class FormatError(ValueError):
    """A file that is not ours, or of a format version this release cannot read."""


def check_finite(array: np.ndarray, name: str) -> None:
    """Raise ``ValueError`` naming ``name`` if ``array`` holds NaN or inf."""
    if not np.isfinite(array).all():
        bad = np.argwhere(~np.isfinite(array))[0].tolist()
        raise ValueError(f"{name} contains NaN or inf (first at index {bad}); check the environment's observations")


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename (all or nothing)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`atomic_write_bytes`)."""
    atomic_write_bytes(path, text.encode("utf-8"))


def save_state(path: str | Path, kind: str, version: int, payload: dict[str, Any]) -> Path:
    """Save ``payload`` as a file of ``kind`` and format ``version``, atomically."""
    import io

    buffer = io.BytesIO()
    torch.save({"kind": kind, "format_version": version, **payload}, buffer)
    path = Path(path)
    atomic_write_bytes(path, buffer.getvalue())
    return path


def load_state(path: str | Path, kind: str, supported: tuple[int, ...]) -> dict[str, Any]:
    """Load a file written by :func:`save_state`, checking its kind and format version.

    :raises FileNotFoundError: if ``path`` does not exist.
    :raises FormatError: if the file is not a ``kind`` file of a supported version.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such file: {path}")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise FormatError(f"{path} is not a {kind} file of sb3-latent-bonus ({type(exc).__name__}: {exc})") from None
    if not isinstance(state, dict) or state.get("kind") != kind:
        found = state.get("kind") if isinstance(state, dict) else type(state).__name__
        raise FormatError(f"{path} is not a {kind} file of sb3-latent-bonus (found kind {found!r})")
    version = state.get("format_version")
    if version not in supported:
        raise FormatError(
            f"{path} has {kind} format version {version!r}; this release reads versions {list(supported)}"
        )
    return state

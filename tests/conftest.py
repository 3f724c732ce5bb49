"""Shared fixtures: every test writes only under pytest's temporary folders."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(autouse=True)
def _in_tmp_path(tmp_path: os.PathLike[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """Run every test in its own temporary folder, so relative output paths land there (Minari's
    local datasets too, instead of ``~/.minari/datasets``)."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(Path(tmp_path) / "minari-datasets"))

"""Shared fixtures: every test writes only under pytest's temporary folders."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(autouse=True)
def _in_tmp_path(tmp_path: os.PathLike[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """Run every test in its own temporary folder, so relative output paths land there."""
    monkeypatch.chdir(tmp_path)

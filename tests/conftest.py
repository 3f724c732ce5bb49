"""Shared fixtures: every test writes only under pytest's temporary folders."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(autouse=True)
def _in_tmp_path(
    tmp_path: os.PathLike[str], tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Run every test in its own temporary folder, so relative output paths land there (Minari's
    local datasets too, instead of ``~/.minari/datasets``, and the folder SB3's ``learn`` makes
    for its default logger, instead of a new ``SB3-<date>`` folder in the system's temp folder
    per call)."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(Path(tmp_path) / "minari-datasets"))
    # one folder for the session, beside the tests' own (tests list what their tmp_path holds)
    monkeypatch.setenv("SB3_LOGDIR", str(tmp_path_factory.getbasetemp() / "sb3-logs"))

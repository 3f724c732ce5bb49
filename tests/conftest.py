"""Shared fixtures: every test writes only under pytest's temporary folders."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session", autouse=True)
def _sb3_logdir(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """Point the folder SB3's ``learn`` makes for its default logger into pytest's temporary
    folder, instead of a new ``SB3-<date>`` folder in the system's temp folder per call: one
    folder for the session, beside the tests' own (tests list what their ``tmp_path`` holds).
    Session-scoped, so it is set before any module-scoped fixture starts a process (a worker
    pool, Ray) that inherits the environment and would otherwise miss it."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("SB3_LOGDIR", str(tmp_path_factory.getbasetemp() / "sb3-logs"))
        yield


@pytest.fixture(autouse=True)
def _in_tmp_path(tmp_path: os.PathLike[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """Run every test in its own temporary folder, so relative output paths land there (Minari's
    local datasets too, instead of ``~/.minari/datasets``)."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(Path(tmp_path) / "minari-datasets"))

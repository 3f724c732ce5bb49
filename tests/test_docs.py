"""Every Python code block of the README and the docs runs (as Minari does)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
BLOCK = re.compile(r"^```python\n(.*?)^```", re.MULTILINE | re.DOTALL)


def _blocks() -> list[tuple[str, int, str]]:
    out = []
    for page in PAGES:
        for i, match in enumerate(BLOCK.finditer(page.read_text())):
            out.append((str(page.relative_to(ROOT)), i, match.group(1)))
    return out


@pytest.mark.parametrize(("page", "index", "code"), _blocks(), ids=lambda v: str(v)[:40])
def test_code_block_runs(page: str, index: int, code: str) -> None:
    exec(compile(code, f"{page}[{index}]", "exec"), {"__name__": "__docs__"})


def test_there_are_blocks_to_run() -> None:
    assert len(_blocks()) >= 4

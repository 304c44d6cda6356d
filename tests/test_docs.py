"""The Python examples in README.md and docs/*.md run as written (docs are code CI runs)."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FENCE = re.compile(r"```python\n(.*?)```", re.DOTALL)
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCKS = [
    pytest.param(page, i, code, id=f"{page.relative_to(ROOT)}[{i}]")
    for page in PAGES
    for i, code in enumerate(FENCE.findall(page.read_text()))
]


def test_there_are_examples():
    assert len(BLOCKS) >= 5


@pytest.mark.parametrize(("page", "index", "code"), BLOCKS)
def test_example_runs(page, index, code, tmp_path, monkeypatch):
    # The examples name files relative to the repository root (examples/...) and write
    # their outputs into the working directory: run them in a scratch folder beside a link.
    os.symlink(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"{page.name}[{index}]", "exec"), {"__name__": "__docs__"})

"""The Python examples in README.md and docs/*.md run as written and print what the docs show.

Docs are code CI runs. A comment starting with ``# -> `` in an example is the output the doc
claims: the lines of such comments, in the order they appear in the block, are the expected
standard output of the block, parsed from the doc itself (so the doc and the test cannot drift
apart). The comment sits at the end of the line that prints, or on its own lines after a loop
that prints. In an expected line, a number matches a printed number that rounds to it at the
precision the doc shows (``-0.0820`` matches ``-0.08201``, not ``-0.0821``), ``...`` matches any
text, a line holding only ``...`` matches any number of printed lines, and runs of spaces match
runs of spaces. Every printed line must be matched, and every block must claim something: an
expected output or an ``assert`` statement.
"""

from __future__ import annotations

import ast
import math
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

MARK = "# -> "
NUMBER = r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?"
_PIECE = re.compile(rf"(\.\.\.)|({NUMBER})|(\s+)")


def expected_output(code: str) -> list[str]:
    """The ``# -> `` comment lines of an example, in order (the marker and trailing blanks off)."""
    out = []
    for line in code.splitlines():
        at = line.find(MARK)
        if at >= 0 and (at == 0 or line[:at].strip() == "" or line[at - 1] == " "):
            out.append(line[at + len(MARK) :].rstrip())
        elif line.strip() == MARK.strip():
            out.append("")
    return out


def _line_pattern(expected: str) -> tuple[re.Pattern[str], list[str]]:
    """A regex matching the printed lines that ``expected`` stands for, and its numbers."""
    parts, numbers, pos = [], [], 0
    for m in _PIECE.finditer(expected):
        parts.append(re.escape(expected[pos : m.start()]))
        if m.group(1):
            parts.append(".*?")
        elif m.group(2):
            parts.append(f"({NUMBER})")
            numbers.append(m.group(2))
        else:
            parts.append(r"\s+")
        pos = m.end()
    parts.append(re.escape(expected[pos:]))
    return re.compile("".join(parts)), numbers


def _half_unit(token: str) -> float:
    """Half a unit in the last digit ``token`` shows (``-0.0820``: 5e-5; ``1e-3``: 5e-4)."""
    mantissa, _, exponent = token.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 0.5 * 10.0 ** (int(exponent or 0) - decimals)


def line_matches(expected: str, printed: str) -> bool:
    """Whether ``printed`` is ``expected`` with every number to the precision ``expected`` shows."""
    pattern, numbers = _line_pattern(expected.strip())
    m = pattern.fullmatch(printed.strip())
    if m is None:
        return False
    for want, got in zip(numbers, m.groups(), strict=True):
        w, g = float(want), float(got)
        if not math.isfinite(g) or abs(g - w) > _half_unit(want) * (1 + 1e-9) + 1e-15 * abs(w):
            return False
    return True


def output_matches(expected: list[str], printed: list[str]) -> bool:
    """Whether the printed lines are the expected ones (``...`` lines match any run of lines)."""
    memo: dict[tuple[int, int], bool] = {}

    def match(i: int, j: int) -> bool:
        if (i, j) not in memo:
            if i == len(expected):
                ok = j == len(printed)
            elif expected[i].strip() == "...":
                ok = any(match(i + 1, k) for k in range(j, len(printed) + 1))
            else:
                ok = j < len(printed) and line_matches(expected[i], printed[j])
                ok = ok and match(i + 1, j + 1)
            memo[i, j] = ok
        return memo[i, j]

    return match(0, 0)


def test_there_are_examples():
    assert len(BLOCKS) >= 5


def test_the_comparison_holds_numbers_to_the_printed_precision():
    assert line_matches("stable margin = -0.0820", "stable margin = -0.08201")
    assert line_matches("stable margin = -0.0820", "stable margin = -0.08204999")
    assert not line_matches("stable margin = -0.0820", "stable margin = -0.0821")
    assert not line_matches("stable margin = -0.0820", "stable margin = 0.0820")
    assert not line_matches("stable margin = -0.0820", "unstable margin = -0.0820")
    assert line_matches("x 0.92  [0.65, 0.99]", "x  0.917  [0.646, 0.985]")
    assert not line_matches("x 0.92  [0.65, 0.99]", "x  0.917  [0.646, 0.996]")
    assert line_matches("1e-3 2.0", "0.00104 2.0000001")
    assert not line_matches("1000", "1001") and line_matches("1000", "1000")
    assert line_matches("mu = ... done", "mu = 1.5 (fixed) done")
    assert not line_matches("0.5", "nan")
    assert output_matches(["a", "...", "b 1"], ["a", "x", "y", "b 1"])
    assert output_matches(["a", "...", "b 1"], ["a", "b 1"])
    assert not output_matches(["a"], ["a", "extra line the doc does not show"])
    assert not output_matches(["a", "b"], ["a"])
    code = 'print(1)  # -> 1\nx = "# -> not a comment"\nfor i in r:\n    print(i)\n# -> 2\n'
    assert expected_output(code) == ["1", "2"]


@pytest.mark.parametrize(("page", "index", "code"), BLOCKS)
def test_example_runs_and_prints_what_the_doc_shows(page, index, code, tmp_path, monkeypatch,
                                                    capsys):  # fmt: skip
    expected = expected_output(code)
    asserts = any(isinstance(node, ast.Assert) for node in ast.walk(ast.parse(code)))
    assert expected or asserts, "the example claims nothing: show its output (# -> ) or assert"
    # The examples name files relative to the repository root (examples/...) and write
    # their outputs into the working directory: run them in a scratch folder beside a link.
    os.symlink(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"{page.name}[{index}]", "exec"), {"__name__": "__docs__"})
    printed = [line.rstrip() for line in capsys.readouterr().out.splitlines()]
    assert output_matches(expected, printed), (
        "the example printed\n" + "\n".join(printed) + "\nbut the doc shows\n" + "\n".join(expected)
    )

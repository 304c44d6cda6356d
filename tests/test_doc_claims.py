"""Every number quoted in docs/*.md is a claim with a test, or says why it is not one.

For each ``docs/<stem>.md`` the table ``tests/doc_claims/<stem>.toml`` lists claims::

    [[claim]]
    text = "a = 1.459418"        # a substring of one line of the doc, exactly as written
    test = "tests/test_errata_claims.py::test_k0_worked_example"

    [[claim]]
    text = "dt = 0.05"
    kind = "input"               # input | default | definition | identifier
    why = "a parameter the example chooses, not a result"

The checker requires, per doc:

* every number token (``NUMBER`` below, also inside code blocks) on every line lies inside an
  occurrence of some claim's ``text`` on that same line;
* every claim's ``text`` occurs in the doc (no stale claims);
* every ``test`` names an existing test file that defines that function (``file::func`` or
  ``file::Class::method``), found by parsing the file, not importing it;
* a ``kind`` is one of ``KINDS`` and comes with a non-empty ``why``; a claim has a ``test`` or a
  ``kind`` (or both).

It imports nothing from the library, so it runs in well under a second.
"""

from __future__ import annotations

import ast
import re
import tomllib
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
TABLES = ROOT / "tests" / "doc_claims"

NUMBER = re.compile(r"\d+\.\d+|\d+(\.\d+)?e[-+]?\d+|\d+(\.\d+)? ?%")
KINDS = frozenset({"input", "default", "definition", "identifier"})
KEYS = frozenset({"text", "test", "kind", "why"})

DOC_PATHS = sorted(DOCS.glob("*.md"))


def _table_path(doc: Path) -> Path:
    return TABLES / f"{doc.stem}.toml"


def _load_claims(doc: Path) -> list[dict]:
    with _table_path(doc).open("rb") as fh:
        data = tomllib.load(fh)
    unknown = set(data) - {"claim"}
    if unknown:
        raise AssertionError(f"{_table_path(doc).name}: unknown top-level keys {sorted(unknown)}")
    claims = data.get("claim", [])
    if not isinstance(claims, list):
        raise AssertionError(f"{_table_path(doc).name}: `claim` must be an array of tables")
    return claims


@cache
def _defined_tests(path: Path) -> frozenset[str]:
    """Names ``func`` and ``Class::method`` of the test functions defined in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    names: set[str] = set()
    funcs = (ast.FunctionDef, ast.AsyncFunctionDef)
    for node in tree.body:
        if isinstance(node, funcs):
            names.add(node.name)
        elif isinstance(node, ast.ClassDef):
            for item in node.body:
                if isinstance(item, funcs):
                    names.add(f"{node.name}::{item.name}")
    return frozenset(names)


def _check_claim_fields(i: int, claim: dict) -> list[str]:
    where = f"claim #{i + 1} ({claim.get('text')!r})"
    problems = []
    unknown = set(claim) - KEYS
    if unknown:
        problems.append(f"{where}: unknown keys {sorted(unknown)}")
    text = claim.get("text")
    if not isinstance(text, str) or not text.strip():
        problems.append(f"{where}: `text` must be a non-empty string")
    if "test" not in claim and "kind" not in claim:
        problems.append(f"{where}: give a `test` that asserts it, or a `kind` and `why`")
    if "kind" in claim:
        if claim["kind"] not in KINDS:
            problems.append(f"{where}: kind {claim['kind']!r} is not one of {sorted(KINDS)}")
        why = claim.get("why")
        if not isinstance(why, str) or not why.strip():
            problems.append(f"{where}: kind {claim['kind']!r} needs a non-empty `why`")
    elif "why" in claim:
        problems.append(f"{where}: `why` without a `kind`")
    if "test" in claim:
        problems.extend(f"{where}: {p}" for p in _check_test_ref(claim["test"]))
    return problems


def _check_test_ref(ref: object) -> list[str]:
    if not isinstance(ref, str) or "::" not in ref:
        return [f"test {ref!r} must read 'tests/test_x.py::func' or '...::Class::method'"]
    file_part, name = ref.split("::", 1)
    path = ROOT / file_part
    if not file_part.startswith("tests/") or not path.name.startswith("test_"):
        return [f"test {ref!r}: {file_part} is not a test file under tests/"]
    if not path.is_file():
        return [f"test {ref!r}: no file {file_part}"]
    if name not in _defined_tests(path):
        return [f"test {ref!r}: {file_part} defines no test {name!r}"]
    return []


def _uncovered_tokens(lines: list[str], claims: list[dict]) -> list[tuple[int, str, str]]:
    """(line number, token, line) for every number token no claim text covers on its line."""
    texts = [c["text"] for c in claims if isinstance(c.get("text"), str) and c["text"]]
    missing = []
    for lineno, line in enumerate(lines, start=1):
        spans = []
        for text in texts:
            start = line.find(text)
            while start != -1:
                spans.append((start, start + len(text)))
                start = line.find(text, start + 1)
        for m in NUMBER.finditer(line):
            if not any(a <= m.start() and m.end() <= b for a, b in spans):
                missing.append((lineno, m.group(), line.strip()))
    return missing


@pytest.mark.parametrize("doc", DOC_PATHS, ids=[p.name for p in DOC_PATHS])
def test_doc_numbers_are_claimed(doc: Path) -> None:
    rel = doc.relative_to(ROOT)
    table = _table_path(doc)
    lines = doc.read_text(encoding="utf-8").splitlines()
    if not table.is_file():
        tokens = _uncovered_tokens(lines, [])
        listing = "\n".join(f"  {rel}:{n}: {tok!r}   | {line}" for n, tok, line in tokens)
        pytest.fail(
            f"{rel} has no claims table {table.relative_to(ROOT)} "
            f"({len(tokens)} number tokens):\n{listing}"
        )
    claims = _load_claims(doc)
    problems = []
    for i, claim in enumerate(claims):
        problems.extend(_check_claim_fields(i, claim))
    text = "\n".join(lines)
    for claim in claims:
        t = claim.get("text")
        if isinstance(t, str) and t and ("\n" in t or t not in text):
            problems.append(f"stale claim: {t!r} occurs on no line of {rel}")
    for lineno, tok, line in _uncovered_tokens(lines, claims):
        problems.append(f"{rel}:{lineno}: number {tok!r} has no claim   | {line}")
    assert not problems, f"{table.relative_to(ROOT)}:\n" + "\n".join(problems)


def test_every_table_has_its_doc() -> None:
    orphans = sorted(p.name for p in TABLES.glob("*.toml") if not (DOCS / f"{p.stem}.md").is_file())
    assert not orphans, f"tests/doc_claims tables without a docs/<stem>.md: {orphans}"


def test_checker_catches_uncovered_and_partial_tokens() -> None:
    lines = ["rho_b = 1.12909677 and 3 % and 1e-6", "n = 12 only"]
    claims = [{"text": "rho_b = 1.1290"}, {"text": "3 %"}]
    missing = [(n, tok) for n, tok, _ in _uncovered_tokens(lines, claims)]
    assert missing == [(1, "1.12909677"), (1, "1e-6")]


def test_checker_rejects_bad_claims() -> None:
    here = f"tests/{Path(__file__).name}"
    assert (
        _check_claim_fields(0, {"text": "x", "test": f"{here}::test_every_table_has_its_doc"}) == []
    )
    assert _check_claim_fields(0, {"text": "x", "test": f"{here}::no_such_test"})
    assert _check_claim_fields(0, {"text": "x", "test": "tests/nope.py::f"})
    assert _check_claim_fields(0, {"text": "x", "kind": "input"})
    assert _check_claim_fields(0, {"text": "x", "kind": "guess", "why": "w"})
    assert _check_claim_fields(0, {"text": "x"})
    assert _check_claim_fields(0, {"text": "x", "kind": "input", "why": "chosen"}) == []


def test_checker_finds_methods_of_classes(tmp_path: Path) -> None:
    src = tmp_path / "test_mod.py"
    src.write_text("def test_a():\n    pass\n\nclass TestB:\n    def test_c(self):\n        pass\n")
    assert _defined_tests(src) == {"test_a", "TestB::test_c"}

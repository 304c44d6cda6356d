"""The dependency direction of DESIGN.md, checked by an AST walk over src/beaconpursuit."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "beaconpursuit"

BASE = {"", "_types", "errors", "_numba_cache", "atomic"}
# Which wings a wing may import (DESIGN.md, "Which wing may import which"); prefixes of
# dotted module paths inside the package; "" is the package root (the lazy API table).
ALLOWED: dict[str, set[str]] = {
    "_types": {""},
    "errors": {""},
    "_numba_cache": set(),
    "atomic": set(),
    "params": BASE,
    "system": BASE | {"params", "system"},
    "theory": BASE | {"params", "system", "theory"},
    "simulation": BASE
    | {"params", "system", "simulation", "theory.equilibria", "theory.pure_shape"},
    "files": BASE | {"params", "files", "simulation.trajectory", "simulation.initial"},
    "robots": BASE | {"params", "system", "robots", "theory.design"},
    "views": BASE | {"params", "system", "theory", "simulation", "files", "robots", "views"},
    "cli": {"*"},
    "__main__": {"cli"},
    "__init__": {"*"},
}
EXTRA = {"ensembles": {"files.store"}}
# Rule 3: these wings import only numpy, scipy, numba and the standard library at module level.
LEAN_WINGS = {
    "system",
    "theory",
    "simulation",
    "params",
    "errors",
    "_types",
    "_numba_cache",
    "atomic",
}
LEAN_THIRD_PARTY = {"numpy", "scipy", "numba"}


def modules():
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__" and len(parts) > 1:
            parts = parts[:-1]
        yield path, ".".join(parts)


def resolve(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    base = module.split(".") if module != "__init__" else []
    if not is_package:
        base = base[:-1]
    up = node.level - 1
    base = base[: len(base) - up] if up else base
    tail = node.module.split(".") if node.module else []
    return ".".join(base + tail)


def imports(path: Path, module: str):
    """Yield (target, is_internal, at_module_level) for every import in the file."""
    tree = ast.parse(path.read_text(), filename=str(path))
    is_package = path.name == "__init__.py"
    top_level = set()
    for stmt in tree.body:
        if isinstance(stmt, ast.If) and "TYPE_CHECKING" in ast.unparse(stmt.test):
            continue
        for node in ast.walk(stmt) if isinstance(stmt, ast.Try | ast.If) else [stmt]:
            top_level.add(id(node))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                name = alias.name
                internal = name.split(".")[0] == "beaconpursuit"
                target = ".".join(name.split(".")[1:]) if internal else name
                yield target, internal, id(node) in top_level
        elif isinstance(node, ast.ImportFrom):
            if node.level and node.module is None:  # from .. import a: a module, or a name
                base = resolve(node, module, is_package)
                for alias in node.names:
                    sub = ".".join(filter(None, (base, alias.name)))
                    where = SRC.joinpath(*sub.split("."))
                    is_module = where.is_dir() or where.with_suffix(".py").is_file()
                    yield sub if is_module else base, True, id(node) in top_level
            elif node.level:
                yield resolve(node, module, is_package), True, id(node) in top_level
            elif node.module and node.module.split(".")[0] == "beaconpursuit":
                yield ".".join(node.module.split(".")[1:]), True, id(node) in top_level
            elif node.module:
                yield node.module, False, id(node) in top_level


def allowed(module: str, target: str) -> bool:
    wing = module.split(".")[0]
    rules = ALLOWED[wing] | EXTRA.get(module, set())
    if "*" in rules:
        return True
    return any(target == p or (p and target.startswith(p + ".")) for p in rules)


ALL = list(modules())


@pytest.mark.parametrize(("path", "module"), ALL, ids=[m for _, m in ALL])
def test_imports_follow_the_design(path, module):
    wing = module.split(".")[0]
    for target, internal, top in imports(path, module):
        if internal:
            assert allowed(module, target), f"{module} may not import {target or 'the root'}"
        else:
            root = target.split(".")[0]
            if root == "matplotlib":
                assert wing in {"views", "cli"}, f"{module} imports matplotlib outside views"
            if wing in LEAN_WINGS and top:
                assert root in LEAN_THIRD_PARTY or root in sys.stdlib_module_names, (
                    f"{module} imports {target} at module level; import it inside the function"
                )


def test_import_is_light():
    """`import beaconpursuit` loads neither numba, scipy, matplotlib nor xarray."""
    code = (
        "import sys, beaconpursuit; "
        "print(sorted(m for m in ('numba', 'scipy', 'matplotlib', 'xarray', 'rich') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_public_table_resolves():
    import beaconpursuit

    assert len(beaconpursuit.__all__) >= 10
    for name in beaconpursuit.__all__:
        assert getattr(beaconpursuit, name) is not None

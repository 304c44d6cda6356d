"""The dependency direction of DESIGN.md, checked by an AST walk over src/beaconpursuit."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "beaconpursuit"

# Shared vocabulary every wing may use; "" is the package root (the lazy API table).
BASE = {"", "_types", "errors", "checks", "atomic", "numba_cache"}
# Which wings a wing may import (DESIGN.md, "Which wing may import which"); prefixes of
# dotted module paths inside the package.
ALLOWED: dict[str, set[str]] = {
    "_types": {""},
    "errors": {""},
    "checks": {"", "_types", "errors"},
    "atomic": set(),
    "numba_cache": set(),
    "params": BASE,
    "system": BASE | {"params", "system"},
    "theory": BASE | {"params", "system", "theory"},
    "simulation": BASE
    | {"params", "system", "simulation", "theory.equilibria", "theory.pure_shape"},
    "ensembles": BASE
    | {
        "params",
        "system",
        "simulation",
        "files",
        "ensembles",
        "theory.equilibria",
        "theory.orbits",
    },
    "files": BASE | {"params", "system", "files", "simulation.trajectory", "simulation.initial"},
    "robots": BASE | {"params", "system", "simulation", "robots", "theory.design"},
    "views": BASE
    | {"params", "system", "theory", "simulation", "ensembles", "files", "robots", "views"},
    "cli": {"*"},
    "__main__": {"cli"},
    "__init__": {"*"},
}
# The compiled engine: its files may share private names (rule 6).
ENGINE = ("simulation.engine",)
# Private modules outside the engine: each is run as a script (``python -m``) by the wheel's
# build hook and the tests, and imported by no module of the package.
SCRIPTS = {"cli._precompile"}
# Subpackages whose __init__ is more than a table of contents: cli's is the command registry,
# the group and the console script's entry point (DESIGN.md).
ENTRY_POINTS = {"cli"}
# Rule 3: these wings import only numpy, scipy, numba and the standard library at module level.
LEAN_WINGS = {
    "system",
    "theory",
    "simulation",
    "params",
    "errors",
    "checks",
    "_types",
    "atomic",
    "numba_cache",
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
    rules = ALLOWED[wing]
    if "*" in rules:
        return True
    return any(target == p or (p and target.startswith(p + ".")) for p in rules)


ALL = list(modules())

# The explorer's library (the optional [explore] extra), and the modules that may import it at
# module level: they are imported only when the explorer is started.
EXPLORER_LIBRARIES = {"panel", "bokeh", "param", "pyviz_comms"}
EXPLORER_PAGE = ("views.explore.page", "views.explore.server")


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
            if root in EXPLORER_LIBRARIES:
                # the optional [explore] extra: its page only, or inside the CLI command's function
                assert module.startswith("views.explore") or (wing == "cli" and not top), (
                    f"{module} imports {target}: only views.explore may (the [explore] extra)"
                )
                assert not top or module in EXPLORER_PAGE, (
                    f"{module} imports {target} at module level; only {EXPLORER_PAGE} may"
                )
            if wing in LEAN_WINGS and top:
                assert root in LEAN_THIRD_PARTY or root in sys.stdlib_module_names, (
                    f"{module} imports {target} at module level; import it inside the function"
                )


def test_import_is_light():
    """`import beaconpursuit` loads none of numba, scipy, matplotlib, xarray, rich, panel, bokeh."""
    code = (
        "import sys, beaconpursuit; beaconpursuit.explore; "
        "print(sorted(m for m in ('numba', 'scipy', 'matplotlib', 'xarray', 'rich', 'panel', "
        "'bokeh') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_public_table_resolves():
    import beaconpursuit

    assert len(beaconpursuit.__all__) >= 10
    for name in beaconpursuit.__all__:
        assert getattr(beaconpursuit, name) is not None


def in_engine(module: str) -> bool:
    return any(module == e or module.startswith(e + ".") for e in ENGINE)


def module_file(module: str) -> Path | None:
    where = SRC.joinpath(*module.split(".")) if module else SRC
    if module and where.with_suffix(".py").is_file():
        return where.with_suffix(".py")
    if (where / "__init__.py").is_file():
        return where / "__init__.py"
    return None


def imported_names(path: Path, module: str):
    """Yield (source module, name) for each name a file takes from another module."""
    tree = ast.parse(path.read_text(), filename=str(path))
    is_package = path.name == "__init__.py"
    for node in ast.walk(tree):
        if not isinstance(node, ast.ImportFrom):
            continue
        if node.level:
            source = resolve(node, module, is_package)
        elif node.module and node.module.split(".")[0] == "beaconpursuit":
            source = ".".join(node.module.split(".")[1:])
        else:
            continue
        for alias in node.names:
            yield source, alias.name


def file_edges(path: Path, module: str):
    """The files this file imports, at any depth of the code (TYPE_CHECKING blocks left out)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    skip = set()
    for stmt in ast.walk(tree):
        if isinstance(stmt, ast.If) and "TYPE_CHECKING" in ast.unparse(stmt.test):
            skip.update(id(n) for n in ast.walk(stmt))
    is_package = path.name == "__init__.py"
    for node in ast.walk(tree):
        if id(node) in skip or not isinstance(node, ast.ImportFrom | ast.Import):
            continue
        if isinstance(node, ast.Import):
            targets = [
                ".".join(a.name.split(".")[1:])
                for a in node.names
                if a.name.split(".")[0] == "beaconpursuit"
            ]
        elif node.level or (node.module or "").split(".")[0] == "beaconpursuit":
            base = (
                resolve(node, module, is_package)
                if node.level
                else ".".join(node.module.split(".")[1:])
            )
            targets = []
            for alias in node.names:
                sub = ".".join(filter(None, (base, alias.name)))
                targets.append(sub if module_file(sub) else base)
        else:
            continue
        for target in targets:
            where = module_file(target)
            if where is not None and where != path:
                yield where


def test_no_private_name_crosses_files():
    """Rule 6: `_x` is private to its file; only the compiled engine shares private names."""
    crossing = []
    for path, module in ALL:
        if in_engine(module):
            continue
        for source, name in imported_names(path, module):
            private = name.startswith("_") and not name.startswith("__")
            if not private or in_engine(source) or in_engine(f"{source}.{name}".strip(".")):
                continue
            crossing.append(f"{module} imports {name} from {source or 'the root'}")
    assert not crossing, "\n".join(crossing)


def test_private_modules_only_in_the_engine():
    """A module is named after its concept; `_x.py` is left for the engine's compiled files."""
    named = {"_types", "__init__", "__main__"}
    private = [
        module
        for path, module in ALL
        if path.stem.startswith("_")
        and path.stem not in named
        and not in_engine(module)
        and module not in SCRIPTS
    ]
    assert not private, private
    scripts = {module_file(m) for m in SCRIPTS}
    users = [module for path, module in ALL if scripts & set(file_edges(path, module))]
    assert not users, f"{users} import a module that only runs as a script: give it a name"


def test_no_cycle_between_files():
    graph = {path: set(file_edges(path, module)) for path, module in ALL}
    state: dict[Path, int] = {}
    cycles = []

    def visit(node: Path, stack: list[Path]) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                ring = [*stack[stack.index(nxt) :], nxt]
                cycles.append(" -> ".join(str(p.relative_to(SRC)) for p in ring))
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = 2

    for path in sorted(graph):
        if path not in state:
            visit(path, [])
    assert not cycles, "\n".join(cycles)


SUBPACKAGES = [
    (path, module)
    for path, module in ALL
    if path.name == "__init__.py"
    and path.parent != SRC
    and module not in ENTRY_POINTS
    and not in_engine(module)
]


@pytest.mark.parametrize(("path", "module"), SUBPACKAGES, ids=[m for _, m in SUBPACKAGES])
def test_subpackage_init_is_a_table_of_contents(path, module):
    """A docstring, imports of its own modules' public names and ``__all__``; nothing else."""
    tree = ast.parse(path.read_text(), filename=str(path))
    for stmt in tree.body:
        if isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant):
            continue
        if isinstance(stmt, ast.Assign) and [ast.unparse(t) for t in stmt.targets] == ["__all__"]:
            continue
        assert isinstance(stmt, ast.ImportFrom), f"{module}/__init__.py defines {ast.unparse(stmt)}"
        assert stmt.level == 1 and stmt.module, f"{module}/__init__.py: {ast.unparse(stmt)}"
        private = [a.name for a in stmt.names if a.name.startswith("_")]
        assert not private, f"{module}/__init__.py re-exports private names {private}"


def test_tables_of_contents_resolve():
    """Every name a subpackage lists in ``__all__`` is there."""
    import importlib

    for _, module in SUBPACKAGES:
        mod = importlib.import_module(f"beaconpursuit.{module}")
        for name in getattr(mod, "__all__", ()):
            assert hasattr(mod, name), f"beaconpursuit.{module} lists {name} but lacks it"


def test_exports_name_their_modules():
    """The lazy table points at real modules that define each name."""
    import importlib

    import beaconpursuit

    for name, module in beaconpursuit._EXPORTS.items():
        mod = importlib.import_module(module, "beaconpursuit")
        assert hasattr(mod, name), f"{module} has no {name}"

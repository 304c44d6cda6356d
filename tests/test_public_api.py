"""The public API table of ``beaconpursuit/__init__.py``: the lazy ``_EXPORTS`` and the
``TYPE_CHECKING`` imports that type checkers and IDEs read must name the same things."""

import ast
from pathlib import Path

import beaconpursuit

INIT = Path(beaconpursuit.__file__)


def _parts() -> tuple[dict[str, str], dict[str, str]]:
    """(_EXPORTS as written, {name: module} imported under ``if TYPE_CHECKING:``)."""
    exports: dict[str, str] | None = None
    checked: dict[str, str] = {}
    for stmt in ast.parse(INIT.read_text()).body:
        if isinstance(stmt, ast.AnnAssign | ast.Assign):
            targets = [stmt.target] if isinstance(stmt, ast.AnnAssign) else stmt.targets
            if any(isinstance(t, ast.Name) and t.id == "_EXPORTS" for t in targets):
                exports = ast.literal_eval(stmt.value)
        elif isinstance(stmt, ast.If) and ast.unparse(stmt.test) == "TYPE_CHECKING":
            for node in stmt.body:
                assert isinstance(node, ast.ImportFrom), ast.unparse(node)
                module = "." * node.level + (node.module or "")
                for alias in node.names:
                    assert alias.asname is None, ast.unparse(node)
                    assert alias.name not in checked, f"{alias.name} imported twice"
                    checked[alias.name] = module
    assert exports is not None, "no _EXPORTS in __init__.py"
    return exports, checked


def test_type_checking_block_matches_exports():
    exports, checked = _parts()
    assert sorted(set(checked) - set(exports)) == [], "imported but not exported"
    assert sorted(set(exports) - set(checked)) == [], "exported but not imported"
    moved = {name: (exports[name], checked[name]) for name in exports}
    assert {k: v for k, v in moved.items() if v[0] != v[1]} == {}, "modules differ"


def test_every_export_resolves_from_its_module():
    exports, _ = _parts()
    assert beaconpursuit.__all__ == ["__version__", *sorted(exports)]
    for name, module in exports.items():
        value = getattr(beaconpursuit, name)
        assert getattr(__import__(f"beaconpursuit{module}", fromlist=[name]), name) is value

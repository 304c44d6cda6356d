"""Checked readers for the values of a TOML scenario; every failure names the key path.

The readers turn raw ``tomllib`` values into plain Python numbers, raising
:class:`~beaconpursuit.errors.ScenarioError` with the dotted key path (``params.lam``,
``initial.state[2][1]``) and the rule. Angles may also be strings of simple arithmetic in pi,
read by :func:`eval_angle`, a tiny evaluator over a whitelisted AST (never :func:`eval`).
"""

from __future__ import annotations

import ast
import difflib
import json
import math
import numbers
import operator
import re
from collections.abc import Callable, Collection, Mapping
from os import PathLike
from pathlib import Path
from typing import Any

from ..errors import BeaconPursuitError, ScenarioError, show_value

__all__ = [
    "BACKTICKED",
    "REQUIRED",
    "Table",
    "dumps_toml",
    "eval_angle",
    "read_angle",
    "read_angles",
    "read_bool",
    "read_int",
    "read_levels",
    "read_number",
    "read_numbers",
    "read_point",
    "read_points",
    "read_string",
    "scenario_error",
]

REQUIRED: Any = object()
"""Sentinel default: the key must be present."""

BACKTICKED = re.compile(r"^`(?P<name>[A-Za-z_]\w*)(?P<index>\[\d+\])?`:?\s*(?P<rest>.*)$", re.S)
"""An error message that names its argument first: "`lam` must lie in ...", "`mu_b[2]` must
be > 0", "`initial`: agents 0 and 1 coincide"."""

_BINARY: dict[type[ast.operator], Callable[[float, float], float]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
}
_UNARY: dict[type[ast.unaryop], Callable[[float], float]] = {
    ast.USub: operator.neg,
    ast.UAdd: operator.pos,
}
_NAMES: dict[str, float] = {"pi": math.pi}
# Angle strings are short formulas such as "7*pi/12"; a cap keeps the parser's work bounded.
_MAX_EXPRESSION_LENGTH = 200


def _type_name(value: Any) -> str:
    return {bool: "boolean", str: "string", list: "array", dict: "table"}.get(
        type(value), type(value).__name__
    )


def _evaluate(node: ast.AST) -> float:
    if isinstance(node, ast.Expression):
        return _evaluate(node.body)
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, int | float):
            raise ValueError(f"{show_value(node.value)} is not a number")
        return float(node.value)
    if isinstance(node, ast.Name):
        if node.id not in _NAMES:
            raise ValueError(f"unknown name {show_value(node.id)} (only pi is known)")
        return _NAMES[node.id]
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        left, right = _evaluate(node.left), _evaluate(node.right)
        if isinstance(node.op, ast.Div) and right == 0.0:
            raise ValueError("division by zero")
        return _BINARY[type(node.op)](left, right)
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return _UNARY[type(node.op)](_evaluate(node.operand))
    raise ValueError("only numbers, pi, + - * /, unary minus and parentheses are allowed")


# "7pi/12" and "(1+2)pi" mean 7*pi/12 and (1+2)*pi, as people write angles.
_IMPLICIT_PI = re.compile(r"([0-9.)])\s*(?=pi\b)")


def eval_angle(text: str) -> float:
    """Evaluate a simple arithmetic expression in pi, such as ``"7*pi/12"`` (radians).

    Allowed: numbers, the name ``pi``, binary ``+ - * /``, unary ``-``/``+`` and parentheses;
    a number or closing parenthesis right before ``pi`` multiplies it (``"7pi/12"``).
    Anything else (names, calls, attributes, ``**``) is refused; nothing is ever executed.

    Parameters
    ----------
    text : str
        The expression.

    Returns
    -------
    float
        Its value.

    Raises
    ------
    ValueError
        If the text is not such an expression, divides by zero, or is not finite.

    Examples
    --------
    >>> eval_angle("7*pi/12") == 7 * math.pi / 12
    True
    >>> eval_angle("-(pi/4)")
    -0.7853981633974483
    >>> eval_angle("11pi/12") == 11 * math.pi / 12
    True
    """
    if len(text) > _MAX_EXPRESSION_LENGTH:
        raise ValueError(f"expression longer than {_MAX_EXPRESSION_LENGTH} characters")
    text = _IMPLICIT_PI.sub(r"\1*", text)
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise ValueError("not an arithmetic expression") from None
    value = _evaluate(tree)
    if not math.isfinite(value):
        raise ValueError(f"value {value} is not finite")
    return value


def read_number(value: Any, key: str) -> float:
    """A finite real number (TOML integer or float; booleans refused)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ScenarioError(
            f"must be a number, got {_type_name(value)} {show_value(value)}", key=key
        )
    out = float(value)
    if not math.isfinite(out):
        raise ScenarioError(f"must be finite, got {out}", key=key)
    return out


def read_int(value: Any, key: str) -> int:
    """An integer (TOML integer; floats such as ``10.0`` refused)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(
            f"must be an integer, got {_type_name(value)} {show_value(value)}", key=key
        )
    return int(value)


def read_bool(value: Any, key: str) -> bool:
    """A TOML boolean, ``true`` or ``false``."""
    if not isinstance(value, bool):
        raise ScenarioError(
            f"must be a boolean (true or false), got {_type_name(value)} {show_value(value)}",
            key=key,
        )
    return value


def read_string(value: Any, key: str) -> str:
    """A TOML string."""
    if not isinstance(value, str):
        raise ScenarioError(
            f"must be a string, got {_type_name(value)} {show_value(value)}", key=key
        )
    return value


def read_angle(value: Any, key: str) -> float:
    """An angle in radians: a number, or a string such as ``"pi/6"`` (see :func:`eval_angle`)."""
    if isinstance(value, str):
        try:
            return eval_angle(value)
        except ValueError as err:
            raise ScenarioError(
                f"angle expression {show_value(value)} is invalid: {err}; write a number or an "
                f"expression "
                'in pi such as "7*pi/12"',
                key=key,
            ) from None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ScenarioError(
            f'must be an angle (a number or a string such as "pi/6"), got '
            f"{_type_name(value)} {show_value(value)}",
            key=key,
        )
    return read_number(value, key)


def _scalar_or_list(
    value: Any, key: str, n: int | None, read: Callable[[Any, str], float]
) -> float | list[float]:
    if isinstance(value, list):
        if n is not None and len(value) != n:
            raise ScenarioError(
                f"must be one value or a list of n = {n} values (one per agent), "
                f"got a list of {len(value)}",
                key=key,
            )
        return [read(v, f"{key}[{i}]") for i, v in enumerate(value)]
    return read(value, key)


def read_numbers(value: Any, key: str, n: int | None = None) -> float | list[float]:
    """A number, or a list of n numbers (one per agent)."""
    return _scalar_or_list(value, key, n, read_number)


def read_angles(value: Any, key: str, n: int | None = None) -> float | list[float]:
    """An angle, or a list of n angles (one per agent); each a number or a pi expression."""
    return _scalar_or_list(value, key, n, read_angle)


def read_point(value: Any, key: str) -> list[float]:
    """A point ``[x, y]`` of two numbers."""
    if not isinstance(value, list) or len(value) != 2:
        raise ScenarioError(f"must be a point [x, y], got {show_value(value)}", key=key)
    return [read_number(v, f"{key}[{i}]") for i, v in enumerate(value)]


def read_points(value: Any, key: str) -> list[list[float]]:
    """A non-empty list of points ``[[x, y], ...]``."""
    if not isinstance(value, list) or not value:
        raise ScenarioError(
            f"must be a non-empty list of points [x, y], got {show_value(value)}", key=key
        )
    return [read_point(v, f"{key}[{i}]") for i, v in enumerate(value)]


def read_levels(value: Any, key: str) -> list[float]:
    """Sweep levels: a non-empty list of numbers, or ``"start:stop:count"`` (inclusive).

    Examples
    --------
    >>> read_levels("0:0.1:3", "k")
    [0.0, 0.05, 0.1]
    """
    if isinstance(value, str):
        parts = value.split(":")
        try:
            if len(parts) != 3:
                raise ValueError
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
            if count < 1 or not (math.isfinite(start) and math.isfinite(stop)):
                raise ValueError
        except ValueError:
            raise ScenarioError(
                f"must be a list of numbers or 'start:stop:count' (count >= 1), got "
                f"{show_value(value)}",
                key=key,
            ) from None
        if count == 1:
            return [start]
        step = (stop - start) / (count - 1)
        return [start + i * step if i < count - 1 else stop for i in range(count)]
    if not isinstance(value, list) or not value:
        raise ScenarioError(
            f"must be a list of numbers or 'start:stop:count', got {_type_name(value)} "
            f"{show_value(value)}",
            key=key,
        )
    return [read_number(v, f"{key}[{i}]") for i, v in enumerate(value)]


class Table:
    """One TOML table read key by key; unknown keys are refused with the allowed list.

    Parameters
    ----------
    data : Any
        The raw value (must be a TOML table).
    path : str
        Its dotted key path, ``""`` for the document root.
    allowed : collection of str
        The keys this table may hold.
    """

    def __init__(self, data: Any, path: str, allowed: Collection[str]) -> None:
        where = path or "scenario"
        if not isinstance(data, Mapping):
            raise ScenarioError(
                f"must be a table ([{path}]), got {_type_name(data)} {show_value(data)}", key=where
            )
        self.data: Mapping[str, Any] = data
        self.path = path
        for name in data:
            if name not in allowed:
                raise ScenarioError(_unknown_key_message(name, allowed), key=self.key(name))

    def key(self, name: str) -> str:
        """The dotted key path of ``name`` inside this table."""
        return f"{self.path}.{name}" if self.path else name

    def __contains__(self, name: str) -> bool:
        return name in self.data

    def get(self, name: str, read: Callable[[Any, str], Any], default: Any = REQUIRED) -> Any:
        """Read ``name`` with ``read(value, key)``; ``default`` if absent (REQUIRED: error)."""
        if name not in self.data:
            if default is REQUIRED:
                raise ScenarioError("required key is missing", key=self.key(name))
            return default
        return read(self.data[name], self.key(name))


def _unknown_key_message(name: str, allowed: Collection[str]) -> str:
    choices = sorted(allowed)
    close = difflib.get_close_matches(name, choices, n=1)
    hint = f" (did you mean {close[0]}?)" if close else ""
    return f"unknown key{hint}; expected one of {', '.join(choices)}"


def loads_toml(text: str, *, source: str | None = None) -> dict[str, Any]:
    """Parse TOML text; malformed text is a ScenarioError naming the source, line and column."""
    import tomllib

    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        where = f"{source}: " if source else ""
        raise ScenarioError(f"{where}malformed TOML: {err}") from None


def read_text_file(path: str | PathLike[str], what: str) -> str:
    """The text of a scenario or sweep file; a missing or unreadable one is a ScenarioError."""
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{what} file not found: {show_value(str(p))}") from None
    except (OSError, UnicodeDecodeError) as err:
        reason = err.strerror if isinstance(err, OSError) and err.strerror else str(err)
        raise ScenarioError(f"cannot read {what} file {show_value(str(p))}: {reason}") from None


def scenario_error(
    error: BeaconPursuitError,
    section: str = "integrator",
    *,
    aliases: Mapping[str, str] | None = None,
) -> ScenarioError:
    """Restate an error raised on a scenario's values with the key path of ``section``.

    Errors name their argument in backticks (```dt` must be > 0, got 0``); the result names the
    key instead (``integrator.dt: must be > 0, got 0``). Use it on errors that ``simulate``
    raises for the arguments of :meth:`Scenario.simulate_arguments`. ``aliases`` renames
    arguments whose key differs (``{"initial": "state"}``).

    Examples
    --------
    >>> from beaconpursuit.errors import InvalidParameterError
    >>> str(scenario_error(InvalidParameterError("`method` must be one of ['rk4'], got 'x'")))
    "integrator.method: must be one of ['rk4'], got 'x'"
    """
    if isinstance(error, ScenarioError):
        return error
    match = BACKTICKED.match(str(error))
    if match is None:
        return ScenarioError(str(error), key=section)
    name = (aliases or {}).get(match["name"], match["name"])
    key = f"{section}.{name}{match['index'] or ''}"
    return ScenarioError(match["rest"], key=key)


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _toml_key(name: str) -> str:
    return name if _BARE_KEY.fullmatch(name) else json.dumps(name, ensure_ascii=False)


def _toml_value(value: Any, where: str) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        if not math.isfinite(value):
            raise ScenarioError(f"cannot write {value} to TOML (not finite)", key=where)
        return repr(float(value))
    if isinstance(value, str):
        # JSON's escapes (\" \\ \n \t \u00e9 and the rest) are TOML's basic-string escapes.
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        items = (_toml_value(v, f"{where}[{i}]") for i, v in enumerate(value))
        return "[" + ", ".join(items) + "]"
    if isinstance(value, Mapping):
        pairs = (f"{_toml_key(k)} = {_toml_value(v, f'{where}.{k}')}" for k, v in value.items())
        return "{" + ", ".join(pairs) + "}"
    raise ScenarioError(
        f"cannot write {type(value).__name__} {show_value(value)} to TOML", key=where
    )


def _is_table_list(value: Any) -> bool:
    return (
        isinstance(value, list | tuple)
        and bool(value)
        and all(isinstance(v, Mapping) for v in value)
    )


def _write_table(lines: list[str], path: tuple[str, ...], table: Mapping[str, Any]) -> None:
    # A mapping of one key is written inline ({step = 2}); larger ones as [tables], and lists
    # of mappings as [[arrays of tables]], after the plain keys (TOML's order).
    def is_table(v: Any) -> bool:
        return isinstance(v, Mapping) and len(v) != 1

    for key, value in table.items():
        if not is_table(value) and not _is_table_list(value):
            lines.append(f"{_toml_key(key)} = {_toml_value(value, '.'.join((*path, key)))}")
    for key, value in table.items():
        dotted = ".".join(_toml_key(k) for k in (*path, key))
        if is_table(value):
            lines += ["", f"[{dotted}]"]
            _write_table(lines, (*path, key), value)
        elif _is_table_list(value):
            for item in value:
                lines += ["", f"[[{dotted}]]"]
                _write_table(lines, (*path, key), item)


def dumps_toml(data: Mapping[str, Any]) -> str:
    """TOML text of a mapping of plain values, such as :meth:`Scenario.to_dict`'s.

    Nested mappings become tables (a mapping of one key an inline table), lists of mappings
    arrays of tables; :func:`loads_toml` reads the text back to an equal mapping.

    Raises
    ------
    ScenarioError
        For a value TOML cannot hold (None, NaN, inf, an object), naming its key path.

    Examples
    --------
    >>> print(dumps_toml({"name": "a", "law": {"graph": {"step": 2}, "beacons": [{"r": 1.0}]}}))
    name = "a"
    <BLANKLINE>
    [law]
    graph = {step = 2}
    <BLANKLINE>
    [[law.beacons]]
    r = 1.0
    <BLANKLINE>
    """
    lines: list[str] = []
    _write_table(lines, (), data)
    return "\n".join(lines).lstrip("\n") + "\n"

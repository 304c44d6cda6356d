"""Error messages show a value cut to a line: in the API's exceptions and on the CLI's line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from beaconpursuit.cli import EXIT_BAD_INPUT, cli
from beaconpursuit.errors import (
    SHOWN_CHARACTERS,
    InvalidParameterError,
    ScenarioError,
    show_value,
)
from beaconpursuit.files.scenario import parse_scenario
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.initial import random_state
from beaconpursuit.simulation.integrate import check_kernel
from scenarios import small_scenario

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
LONG = "x" * 5000
# A message names the argument, the rule and a value or two of at most about 80 characters.
SHORT_MESSAGE = 5 * SHOWN_CHARACTERS

SMALL = small_scenario(png=False)


def test_show_value_keeps_short_values_as_their_repr():
    for value in (0.5, -3, "pi/6", [1.0, 2.0], None, (1, 2), {"a": 1}, np.float64(2.5)):
        assert show_value(value) == repr(value)
    assert show_value("x" * SHOWN_CHARACTERS) == repr("x" * SHOWN_CHARACTERS)


@pytest.mark.parametrize(
    ("value", "size"),
    [
        (LONG, "(5000 characters)"),
        ("a b " * 1250, "(5000 characters)"),
        ([1.5] * 5000, "(5000 items)"),
        ({f"k{i}": i for i in range(500)}, "(500 items)"),
        (np.arange(10**6, dtype=float), "(shape (1000000,))"),
        (np.zeros((999, 3)), "(shape (999, 3))"),
        (np.zeros(200), "(shape (200,))"),
    ],
)
def test_show_value_cuts_long_values_and_names_their_size(value, size):
    shown = show_value(value)
    if isinstance(value, np.ndarray):
        assert size in shown or f"shape={value.shape}" in shown
    else:
        assert shown.endswith(size)
    assert len(shown) <= SHOWN_CHARACTERS + len("...' ") + len(size)
    assert "..." in shown
    assert "\n" not in shown
    assert shown[:10] == " ".join(repr(value).split())[:10]


def test_show_value_of_a_long_string_is_bounded_work():
    huge = "y" * 10**8
    assert show_value(huge).endswith(f"({10**8} characters)")


def _message(call) -> str:
    with pytest.raises(InvalidParameterError) as info:
        call()
    return str(info.value)


@pytest.mark.parametrize(
    ("call", "size"),
    [
        (lambda: PursuitParams.from_common(3, lam=LONG, mu=1.0, alpha0=0.5, alpha=0.5), "5000"),
        (
            lambda: PursuitParams.from_common(3, lam=0.5, mu=[1.0] * 5000, alpha0=0.5, alpha=0.5),
            "(5000,)",
        ),
        (lambda: random_state(3, beacon=np.zeros(5000)), "(5000,)"),
        (lambda: random_state(3, beacon=[0.5] * 5000), "5000 items"),
        (lambda: random_state(3, radius=LONG), "5000 characters"),
        (lambda: random_state(3, seed=[7] * 5000), "5000 items"),
        (lambda: check_kernel("rk4", LONG), "5000 characters"),
    ],
)
def test_api_errors_cut_long_values(call, size):
    message = _message(call)
    assert size in message
    assert len(message) < SHORT_MESSAGE, message[:300]


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("lam = 0.5", f'lam = "{LONG}"', "params.lam"),
        ('alpha = "pi/6"', f'alpha = "{LONG}"', "params.alpha"),
        ("mu = 1.0", f"mu = [{', '.join(['1.0'] * 5000)}]", "params.mu"),
        ('name = "small"', f'name = "{LONG}/x"', "name"),
        ('kind = "ring"', f'kind = "{LONG}"', "initial.kind"),
        ("dt = 0.01", f'dt = "{LONG}"', "integrator.dt"),
    ],
)
def test_scenario_errors_cut_long_values(old, new, key):
    assert old in SMALL
    with pytest.raises(ScenarioError) as info:
        parse_scenario(SMALL.replace(old, new))
    message = str(info.value)
    assert message.startswith(key)
    assert len(message) < SHORT_MESSAGE, message[:300]


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("replicates = 40", f'replicates = "{LONG}"', "replicates"),
        ('kind = "random"', f'kind = "{LONG}"', "initial.kind"),
    ],
)
def test_sweep_file_errors_cut_long_values(old, new, key):
    from beaconpursuit.files.sweep_file import parse_sweep

    text = (EXAMPLES / "sweep.toml").read_text()
    assert old in text
    with pytest.raises(ScenarioError) as info:
        parse_sweep(text.replace(old, new, 1))
    message = str(info.value)
    assert message.startswith(key) and "(5000 characters)" in message
    assert len(message) < SHORT_MESSAGE, message[:300]


def _cli_error(args) -> str:
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == EXIT_BAD_INPUT, result.output[:300]
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr[:300]
    assert lines[0].startswith("error: ")
    assert "Traceback" not in result.output
    return lines[0]


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("lam = 0.5", f'lam = "{LONG}"'),
        ("mu = 1.0", f"mu = [{', '.join(['1.0'] * 5000)}]"),
        ('name = "small"', f'name = "{LONG}/x"'),
        ("[time]", f"[time]\n{LONG} = 1"),
    ],
)
def test_cli_scenario_errors_are_one_short_line(tmp_path, old, new):
    path = tmp_path / "long.toml"
    path.write_text(SMALL.replace(old, new))
    line = _cli_error(["run", str(path), "--out", str(tmp_path / "out")])
    assert len(line) < SHORT_MESSAGE, line[:300]


@pytest.mark.parametrize(
    "args",
    [
        ["portrait", "--lam", LONG],
        ["design", "1.0", "--lam", LONG],
        ["stability-map", "--x", f"lam={LONG}"],
        ["stability-map", "--x", f"{LONG}=0:1:3"],
    ],
)
def test_cli_option_errors_are_one_short_line(args):
    line = _cli_error(args)
    assert "5000" in line or "500" in line
    assert len(line) < SHORT_MESSAGE, line[:300]


def test_cli_error_line_cuts_any_long_word(capsys):
    # The backstop for a value that no message cut (an OS error naming a path, say).
    from beaconpursuit.cli.common import error_line

    error_line(f"cannot read {'z' * 5000} : no such\nfile")
    line = capsys.readouterr().err
    assert (
        line == f"error: cannot read {'z' * SHOWN_CHARACTERS}... (5000 characters) : no such file\n"
    )

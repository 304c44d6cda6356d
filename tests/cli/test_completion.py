"""Shell completion as docs/cli.md documents it: the command prints each shell's script, and
the script's protocol completes commands and options."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHELLS = ("bash", "zsh", "fish")


def beaconpursuit(env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    """The console script's entry point (``python -m beaconpursuit``) with ``env`` added."""
    return subprocess.run(
        [sys.executable, "-m", "beaconpursuit"],
        env={**os.environ, **env}, capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip


def documented_lines() -> dict[str, str]:
    """shell -> the start-up line the table of docs/cli.md gives for it."""
    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    section = text[text.index("## Shell completion") :]
    section = section[: section.index("\n## ", 1)]
    rows = re.findall(r"^\| (bash|zsh|fish) \(.*?\) \| `(.+)` \|$", section, re.MULTILINE)
    return {shell: line.replace(r"\|", "|") for shell, line in rows}


def test_the_docs_give_a_line_for_every_shell():
    lines = documented_lines()
    assert sorted(lines) == sorted(SHELLS)
    for shell, line in lines.items():
        assert f"_BEACONPURSUIT_COMPLETE={shell}_source beaconpursuit" in line


@pytest.mark.parametrize("shell", SHELLS)
def test_the_command_prints_the_completion_script(shell):
    run = beaconpursuit({"_BEACONPURSUIT_COMPLETE": f"{shell}_source"})
    assert run.returncode == 0, run.stderr
    script = run.stdout
    assert "_beaconpursuit_completion" in script  # the shell function the script defines
    assert f"_BEACONPURSUIT_COMPLETE={shell}_complete" in script  # and how it asks back
    registers = {
        "bash": "complete -o nosort -F _beaconpursuit_completion beaconpursuit",
        "zsh": "compdef _beaconpursuit_completion beaconpursuit",
        "fish": "complete --no-files --command beaconpursuit",
    }
    assert registers[shell] in script
    assert "Usage:" not in script and run.stderr == ""  # a script, not the help or an error


def test_completion_offers_commands_and_options():
    def ask(words: str) -> list[str]:
        cword = str(len(words.split()) - (0 if words.endswith(" ") else 1))
        run = beaconpursuit({"_BEACONPURSUIT_COMPLETE": "bash_complete",
                             "COMP_WORDS": words, "COMP_CWORD": cword})  # fmt: skip
        assert run.returncode == 0, run.stderr
        return [line.split(",", 1)[1] for line in run.stdout.splitlines()]

    assert ask("beaconpursuit stab") == ["stability", "stability-map", "stability-path"]
    options = ask("beaconpursuit run --")
    assert {"--out", "--json", "--force", "--quiet"} <= set(options)


def test_bash_accepts_the_documented_line(tmp_path):
    import shutil

    bash = shutil.which("bash")
    if bash is None:
        pytest.skip("no bash")
    # The documented line, with the package run as python -m (the console script may not be
    # on PATH in a test run): a shim named beaconpursuit on PATH.
    shim = tmp_path / "beaconpursuit"
    shim.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m beaconpursuit "$@"\n')
    shim.chmod(0o755)
    line = documented_lines()["bash"]
    run = subprocess.run(
        [bash, "--norc", "-c", f"{line} && complete -p beaconpursuit"],
        env={**os.environ, "PATH": f"{tmp_path}{os.pathsep}{os.environ['PATH']}"},
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "complete -o nosort -F _beaconpursuit_completion beaconpursuit"

"""The one progress bar of the long commands (private to the command line).

:class:`ProgressBar` is a rich progress bar on stderr with the work done, its rate and the
time left. It is drawn only when stderr is a terminal and the command was not given
``--quiet``; it starts at the first report, so bad input found before any work still gives its
one ``error:`` line alone, and it is erased when the work ends. Each library callback has its
adapter: :meth:`ProgressBar.time` for ``simulate(progress=...)``, :meth:`ProgressBar.count`
for ``progress(done, total)``, :meth:`ProgressBar.step` for ``progress(message)``.
"""

from __future__ import annotations

from typing import Any

import click

QUIET_HELP = "Draw no progress bar (none is drawn off a terminal either)."


def quiet_option(fn: Any) -> Any:
    """The ``--quiet`` option of every command with a progress bar."""
    return click.option("--quiet", "-q", is_flag=True, help=QUIET_HELP)(fn)


def bar_wanted(quiet: bool) -> bool:
    """Whether a bar is drawn: not ``quiet`` and stderr a terminal (rich's interactive test)."""
    if quiet:
        return False
    from rich.console import Console

    return bool(Console(stderr=True).is_interactive)


class ProgressBar:
    """A transient rich progress bar on stderr for one piece of long work.

    Parameters
    ----------
    description : str
        What runs, shown left of the bar.
    quiet : bool
        Never draw (``--quiet``).
    total : int or None
        The work in all, if known before the first report.
    unit : str
        What the rate counts per second ("time units", "chunks", ...).
    """

    def __init__(
        self,
        description: str,
        *,
        quiet: bool = False,
        total: float | None = None,
        unit: str = "",
    ) -> None:
        self._description = description
        self._unit = unit
        self._quiet = quiet
        self._total = total
        self._progress: Any = None  # None: not started yet; False: nothing to draw on
        self._task: Any = None
        self._steps = 0

    @property
    def drawn(self) -> bool:
        """Whether the bar was started on a terminal."""
        return bool(self._progress)

    def _bar(self) -> Any:
        """The started rich ``Progress``, or None when nothing is drawn."""
        if self._progress is None:
            if not bar_wanted(self._quiet):
                self._progress = False
                return None
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._progress = Progress(
                TextColumn("{task.description}"),
                BarColumn(bar_width=24),
                TextColumn("{task.fields[counts]}"),
                TextColumn("{task.fields[rate]}"),
                TimeElapsedColumn(),
                TextColumn("elapsed,"),
                TimeRemainingColumn(),
                TextColumn("left"),
                console=Console(stderr=True),
                transient=True,
            )
            self._progress.start()
            self._task = self._progress.add_task(
                self._description, total=self._total, counts="", rate=""
            )
        return self._progress or None

    def update(self, done: float, total: float | None, counts: str, rate: str = "") -> None:
        """Move the bar to ``done`` of ``total`` with the text ``counts`` and ``rate``.

        The bar refreshes at once: the next piece of work may hold the GIL until it ends,
        starving rich's own refresh thread.
        """
        bar = self._bar()
        if bar is None:
            return
        bar.update(self._task, completed=done, total=total, counts=counts, rate=rate, refresh=True)
        speed = bar.tasks[0].speed
        if rate == "" and speed:
            unit = f" {self._unit}" if self._unit else ""
            bar.update(self._task, rate=f"{speed:.3g}{unit}/s,", refresh=True)

    def time(self, t: float, t_end: float) -> None:
        """``progress(t, t1)`` of :func:`~beaconpursuit.simulation.simulate.simulate`."""
        self.update(t, t_end, f"t = {t:.6g} of {t_end:.6g}")

    def count(self, done: int, total: int) -> None:
        """``progress(done, total)``: ``done`` of ``total`` pieces (chunks, frames, rows)."""
        unit = f" {self._unit}" if self._unit else ""
        self.update(done, total, f"{done}/{total}{unit}")

    def step(self, message: str) -> None:
        """``progress(message)``: the next of ``total`` steps starts."""
        done, self._steps = self._steps, self._steps + 1
        # More steps than expected: keep the bar short of full until the work ends.
        total = self._total if self._total is None or done < self._total else done + 1
        self.update(done, total, f"{done}/{total}: {message}" if total else message)

    def close(self) -> None:
        """Erase the bar (nothing happens when none was drawn)."""
        if self._progress:
            self._progress.stop()
            self._progress = False

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

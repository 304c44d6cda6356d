"""The one progress bar of the long commands (private to the command line).

:class:`ProgressBar` is a rich progress bar on stderr with the work done, its rate and the
time left. It is drawn only when stderr is a terminal and the command was not given
``--quiet``; it starts at the first report, so bad input found before any work still gives its
one ``error:`` line alone, and it is erased when the work ends. Each library callback has its
adapter: :meth:`ProgressBar.time` for ``simulate(progress=...)``, :meth:`ProgressBar.count`
for ``progress(done, total)``, :meth:`ProgressBar.step` for ``progress(message)``.
"""

from __future__ import annotations

import math
from typing import Any


def bar_wanted(quiet: bool) -> bool:
    """Whether a bar is drawn: not ``quiet`` and stderr a terminal (rich's interactive test)."""
    if quiet:
        return False
    from rich.console import Console

    return bool(Console(stderr=True).is_interactive)


def _duration(seconds: float | None) -> str:
    """h:mm:ss, or -:--:-- when unknown."""
    if seconds is None or not math.isfinite(seconds):
        return "-:--:--"
    minutes, secs = divmod(round(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}"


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
    origin : float
        Where :meth:`time` starts (a run's t0).
    """

    def __init__(
        self,
        description: str,
        *,
        quiet: bool = False,
        total: float | None = None,
        unit: str = "",
        origin: float = 0.0,
    ) -> None:
        self._description = description
        self._origin = origin
        self._unit = unit
        self._quiet = quiet
        self._total = total
        self._progress: Any = None  # None: not started yet; False: nothing to draw on
        self._task: Any = None
        self._steps = 0
        self.wide = False
        """Whether the terminal is wide enough (120 columns) for extra figures."""

    def start(self) -> bool:
        """Start the bar (at the first call); whether it is drawn."""
        return self._bar() is not None

    def _bar(self) -> Any:
        """The started rich ``Progress``, or None when nothing is drawn."""
        if self._progress is None:
            if not bar_wanted(self._quiet):
                self._progress = False
                return None
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn

            console = Console(stderr=True)
            # on a narrow terminal extra figures would crop the line (the summary has them)
            self.wide = console.width >= 120
            self._progress = Progress(
                TextColumn("{task.description}"),
                BarColumn(bar_width=16),
                TextColumn("{task.fields[counts]}"),
                TextColumn("{task.fields[rate]} {task.fields[left]} left"),
                console=console,
                transient=True,
            )
            self._progress.start()
            self._task = self._progress.add_task(
                self._description, total=self._total, counts="", rate="", left="-:--:--"
            )
        return self._progress or None

    def update(
        self,
        done: float,
        total: float | None,
        counts: str,
        rate: str = "",
        eta: float | None = None,
        description: str | None = None,
    ) -> None:
        """Move the bar to ``done`` of ``total`` with the text ``counts``.

        ``rate`` and ``eta`` (seconds left) replace the bar's own estimates from the reports'
        times; ``description`` the text left of the bar. The bar refreshes at once: the next
        piece of work may hold the GIL until it ends, starving rich's own refresh thread.
        """
        bar = self._bar()
        if bar is None:
            return
        more = {} if description is None else {"description": description}
        bar.update(self._task, completed=done, total=total, counts=counts, **more)
        task = bar.tasks[0]
        if not rate and task.speed:
            rate = f"{task.speed:.3g}{' ' + self._unit if self._unit else ''}/s,"
        left = task.time_remaining if eta is None else eta
        bar.update(self._task, rate=rate, left=_duration(left), refresh=True)

    def time(self, t: float, t_end: float) -> None:
        """``progress(t, t1)`` of :func:`~beaconpursuit.simulation.simulate.simulate`; the bar
        runs from ``origin`` (the run's t0)."""
        self.update(t - self._origin, t_end - self._origin, f"t = {t:.6g} of {t_end:.6g}")

    def count(self, done: int, total: int) -> None:
        """``progress(done, total)``: ``done`` of ``total`` pieces (chunks, frames, rows)."""
        unit = f" {self._unit}" if self._unit else ""
        self.update(done, total, f"{done}/{total}{unit}")

    def step(self, message: str) -> None:
        """``progress(message)``: the next of ``total`` steps starts."""
        done, self._steps = self._steps, self._steps + 1
        # More steps than expected: keep the bar short of full until the work ends.
        total = self._total if self._total is None or done < self._total else done + 1
        counts = f"{done}/{total}" if total else ""
        self.update(done, total, counts, description=f"{self._description}: {message}")

    def close(self) -> None:
        """Erase the bar (nothing happens when none was drawn)."""
        if self._progress:
            self._progress.stop()
            self._progress = False

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

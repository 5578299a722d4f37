"""Progress reporting for long work (rich progress bars), passed explicitly, never global."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn

__all__ = ["ProgressCallback", "Reporter", "fraction_progress"]

#: Callback a long computation calls with ``(done, total)``.
ProgressCallback = Callable[[float, float], None]


def fraction_progress(update: ProgressCallback) -> Callable[..., None]:
    """Adapt a ``(done, total)`` bar update to callbacks of other signatures.

    Parameters
    ----------
    update : callable
        ``update(done, total)``.

    Returns
    -------
    callable
        Accepts any arguments; the first two numbers are ``(done, total)``, a single number
        is a fraction of one (e.g. ``progress(message, fraction_done)``).
    """

    def cb(*args: Any) -> None:
        nums = [a for a in args if isinstance(a, (int, float)) and not isinstance(a, bool)]
        if len(nums) >= 2:
            update(float(nums[0]), float(nums[1]))
        elif len(nums) == 1:
            update(float(nums[0]), 1.0)

    return cb


@dataclass
class Reporter:
    """Stage-level progress: a bar per stage, plus timings in seconds per stage.

    Parameters
    ----------
    enabled : bool
        Draw bars on stderr; when False only timings are kept.
    """

    enabled: bool = True
    timings_s: dict[str, float] = field(default_factory=dict)
    _progress: Progress | None = None

    @contextmanager
    def session(self) -> Iterator[Reporter]:
        """Open the live display for the duration of a run.

        Yields
        ------
        Reporter
            This reporter.
        """
        if not self.enabled:
            yield self
            return
        self._progress = Progress(
            TextColumn("[bold]{task.description:<38}"),
            BarColumn(),
            TaskProgressColumn(),
            TimeElapsedColumn(),
            console=Console(stderr=True),
            transient=False,
        )
        with self._progress:
            yield self
        self._progress = None

    @contextmanager
    def stage(self, name: str, total: float = 1.0) -> Iterator[ProgressCallback]:
        """Time a stage and yield a ``(done, total)`` callback that advances its bar.

        Parameters
        ----------
        name : str
            Label of the bar (and key of ``timings_s``).
        total : float
            Initial total of the bar.

        Yields
        ------
        callable
            ``update(done, total)``.
        """
        t0 = time.perf_counter()
        task = self._progress.add_task(name, total=total) if self._progress else None

        def update(done: float, tot: float) -> None:
            if self._progress is not None and task is not None:
                self._progress.update(task, completed=done, total=tot)

        try:
            yield update
        finally:
            self.timings_s[name] = time.perf_counter() - t0
            if self._progress is not None and task is not None:
                t = self._progress.tasks[task].total or 1.0
                self._progress.update(task, completed=t)

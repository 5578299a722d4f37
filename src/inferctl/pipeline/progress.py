"""Progress reporting for long work, passed explicitly, never global.

On a terminal: a rich progress bar per stage.  Otherwise (a log file, CI): plain timestamped
lines on stderr, one when a stage starts, at most one per 10 % of progress (and per 30 s), and
one when it ends (``done in 12.3 s``, ``cached``, ``interrupted`` or ``failed``).  A stage
that raised or was interrupted is never shown complete.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, TextIO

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


def _stamp() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


@dataclass
class Reporter:
    """Stage-level progress: bars or log lines, timings in seconds and the source of each stage.

    Parameters
    ----------
    enabled : bool
        Report on ``stream``; when False only timings and sources are kept.
    stream : file, optional
        Where to report (default ``sys.stderr``); bars only if it is a terminal.
    plain : bool, optional
        Force plain lines (``True``) or bars (``False``); default: bars on a terminal.

    Attributes
    ----------
    timings_s : dict
        Seconds per stage label.
    sources : dict
        ``"computed"``, ``"cached"``, ``"interrupted"`` or ``"failed"`` per stage label.
    current : str or None
        Label of the stage running now (set while inside :meth:`stage`).
    """

    enabled: bool = True
    stream: TextIO | None = None
    plain: bool | None = None
    timings_s: dict[str, float] = field(default_factory=dict)
    sources: dict[str, str] = field(default_factory=dict)
    current: str | None = None
    _progress: Progress | None = None

    def _out(self) -> TextIO:
        return self.stream if self.stream is not None else sys.stderr

    def _use_plain(self) -> bool:
        if self.plain is not None:
            return self.plain
        isatty = getattr(self._out(), "isatty", None)
        return not (callable(isatty) and isatty())

    def _line(self, text: str) -> None:
        if self.enabled:
            self._out().write(f"{_stamp()}  {text}\n")
            self._out().flush()

    @contextmanager
    def session(self) -> Iterator[Reporter]:
        """Open the live display (bars) for the duration of a run.

        Yields
        ------
        Reporter
            This reporter.
        """
        if not self.enabled or self._use_plain():
            yield self
            return
        self._progress = Progress(
            TextColumn("[bold]{task.description:<48}"),
            BarColumn(),
            TaskProgressColumn(),
            TimeElapsedColumn(),
            console=Console(file=self._out()),
            transient=False,
        )
        try:
            with self._progress:
                yield self
        finally:
            self._progress = None

    def mark_cached(self, name: str) -> None:
        """Record that the stage ``name`` (running now) was served from the cache.

        Parameters
        ----------
        name : str
            Stage label.
        """
        self.sources[name] = "cached"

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
        self.current = name
        self.sources.pop(name, None)
        prog = self._progress
        task = prog.add_task(name, total=total) if prog else None
        last = {"frac": 0.0, "t": t0}
        if prog is None:
            self._line(f"{name}: started")

        def update(done: float, tot: float) -> None:
            if prog is not None and task is not None:
                prog.update(task, completed=done, total=tot)
                return
            frac = done / tot if tot else 0.0
            now = time.perf_counter()
            if frac - last["frac"] >= 0.1 or (now - last["t"] >= 30.0 and frac > last["frac"]):
                last.update(frac=frac, t=now)
                self._line(f"{name}: {100 * frac:.0f} %")

        outcome = "failed"
        try:
            yield update
            outcome = self.sources.get(name, "computed")
        except KeyboardInterrupt:
            outcome = "interrupted"
            raise
        finally:
            dt = time.perf_counter() - t0
            self.timings_s[name] = dt
            self.sources[name] = outcome
            if outcome in ("computed", "cached"):
                self.current = None  # a stage that raised stays current: it names the interruption
            if prog is not None and task is not None:
                if outcome in ("computed", "cached"):
                    t = prog.tasks[task].total or 1.0
                    label = f"{name} (cached)" if outcome == "cached" else name
                    prog.update(task, completed=t, description=label)
                else:
                    prog.update(task, description=f"{name} ({outcome})")
                    prog.stop_task(task)
            else:
                tail = {"computed": f"done in {dt:.1f} s", "cached": f"cached (loaded in {dt:.1f} s)"}
                self._line(f"{name}: {tail.get(outcome, outcome)}")

"""Progress reporting for long work, passed explicitly, never global.

On a terminal: a rich progress bar per stage.  Otherwise (a log file, CI): plain timestamped
lines on stderr, one when a stage starts, at most one per 10 % of progress (and per 30 s), and
one when it ends (``done in 12.3 s``, ``cached``, ``interrupted`` or ``failed``).  A stage
that raised or was interrupted is never shown complete.  :func:`log_line` writes one such line
(the CLI's ``startup:`` lines before the numerical stack is loaded); :class:`CountProgress`
reports a count of finished items (the sweep's variants) the same two ways.

:mod:`rich` is imported only when a bar is shown, so this module is cheap to import.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:
    from rich.progress import Progress

__all__: list[str] = []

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


def _is_terminal(stream: TextIO) -> bool:
    isatty = getattr(stream, "isatty", None)
    return bool(callable(isatty) and isatty())


def log_line(text: str, stream: TextIO | None = None) -> None:
    """Write one timestamped progress line (``2026-01-01T12:00:00Z  text``) and flush it.

    Parameters
    ----------
    text : str
        The line, without the time stamp.
    stream : file, optional
        Where to write (default ``sys.stderr``).
    """
    out = stream if stream is not None else sys.stderr
    out.write(f"{_stamp()}  {text}\n")
    out.flush()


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
        return not _is_terminal(self._out())

    def _line(self, text: str) -> None:
        if self.enabled:
            log_line(text, self._out())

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
        from rich.console import Console  # noqa: PLC0415 - rich only when a bar is shown
        from rich.progress import (  # noqa: PLC0415
            BarColumn,
            Progress,
            TaskProgressColumn,
            TextColumn,
            TimeElapsedColumn,
        )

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


@dataclass
class CountProgress:
    """Progress over a count of finished items: a bar on a terminal, timestamped lines otherwise.

    Off a terminal one line per finished item (``sweep NAME: 3/8 done (variant v2: ok)``),
    after a first line with the total.  Use as a context manager.

    Parameters
    ----------
    label : str
        Name shown on the bar or at the start of each line.
    total : int
        Number of items.
    completed : int
        Items already finished (e.g. skipped as done by an earlier run).
    enabled : bool
        Report at all.
    stream : file, optional
        Where to report (default ``sys.stderr``).
    plain : bool, optional
        Force lines (``True``) or a bar (``False``); default: a bar on a terminal.
    """

    label: str
    total: int
    completed: int = 0
    enabled: bool = True
    stream: TextIO | None = None
    plain: bool | None = None
    _progress: Progress | None = None
    _task: Any = None
    _t0: float = 0.0

    def _out(self) -> TextIO:
        return self.stream if self.stream is not None else sys.stderr

    def __enter__(self) -> CountProgress:
        self._t0 = time.perf_counter()
        if not self.enabled:
            return self
        if self.plain is False or (self.plain is None and _is_terminal(self._out())):
            from rich.console import Console  # noqa: PLC0415 - rich only when a bar is shown
            from rich.progress import (  # noqa: PLC0415
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
            )

            self._progress = Progress(TextColumn("{task.description}"), BarColumn(),
                                      MofNCompleteColumn(), TimeElapsedColumn(),
                                      console=Console(file=self._out()))
            self._progress.__enter__()
            self._task = self._progress.add_task(self.label, total=self.total,
                                                 completed=self.completed)
        else:
            log_line(f"{self.label}: started, {self.completed}/{self.total} already done", self._out())
        return self

    def advance(self, note: str = "") -> None:
        """Count one more finished item.

        Parameters
        ----------
        note : str
            Shown on its line off a terminal (e.g. ``"variant v2: ok"``).
        """
        self.completed += 1
        if not self.enabled:
            return
        if self._progress is not None:
            self._progress.advance(self._task)
        else:
            tail = f" ({note})" if note else ""
            log_line(f"{self.label}: {self.completed}/{self.total} done{tail}", self._out())

    def __exit__(self, *exc: object) -> None:
        if self._progress is not None:
            self._progress.__exit__(None, None, None)
            self._progress = None
        elif self.enabled:
            dt = time.perf_counter() - self._t0
            state = "done" if exc[0] is None else "stopped"
            log_line(f"{self.label}: {state} in {dt:.1f} s ({self.completed}/{self.total})", self._out())

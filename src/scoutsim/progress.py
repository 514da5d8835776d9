"""Progress for long work: a rich progress bar on a terminal, plain lines otherwise.

Both show operations done / total, the rate and the estimated time left.
"""

from __future__ import annotations

import time

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)


class ProgressReporter:
    """Use as a context manager; `start` once, then `advance` per unit of work."""

    def __init__(self, console: Console, unit: str = "op", plain_every_s: float = 10.0) -> None:
        self.console = console
        self.unit = unit
        self.plain_every_s = plain_every_s
        self.terminal = console.is_terminal
        self._bar: Progress | None = None
        self._task: TaskID | None = None
        self.total = 0
        self.done = 0
        self._started = 0.0
        self._baseline = 0
        self._last_line = 0.0
        self._last_share = -1
        self.description = ""
        self._printed = -1

    def __enter__(self) -> ProgressReporter:
        if self.terminal:
            self._bar = Progress(
                TextColumn("{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[rate]}"),
                TimeElapsedColumn(),
                TextColumn("eta"),
                TimeRemainingColumn(),
                console=self.console,
            )
            self._bar.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.__exit__(*exc)
        elif self.total and self.done > self._baseline and self.done != self._printed:
            self._plain_line(final=exc[0] is None, stopped=exc[0] is not None)

    def start(self, total: int, done: int = 0, description: str = "working") -> None:
        self.total, self.done, self.description = total, done, description
        self._baseline = done
        self._started = self._last_line = time.perf_counter()
        if self._bar is not None:
            self._task = self._bar.add_task(description, total=total, completed=done, rate="")

    def rate(self) -> float:
        elapsed = time.perf_counter() - self._started
        return (self.done - self._baseline) / elapsed if elapsed > 0 else 0.0

    def advance(self, count: int = 1, description: str | None = None) -> None:
        self.done += count
        if description is not None:
            self.description = description
        if self._bar is not None:
            if self._task is None:
                raise RuntimeError("advance() before start()")
            self._bar.update(
                self._task, advance=count, description=self.description, rate=f"{self.rate():.1f} {self.unit}/s"
            )
            return
        share = int(10 * self.done / self.total) if self.total else 0
        now = time.perf_counter()
        if share != self._last_share or now - self._last_line >= self.plain_every_s:
            self._last_share = share
            self._last_line = now
            self._plain_line()

    def log(self, text: str) -> None:
        (self._bar.console if self._bar is not None else self.console).print(text, highlight=False, soft_wrap=True)

    def _plain_line(self, final: bool = False, stopped: bool = False) -> None:
        self._printed = self.done
        rate = self.rate()
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        if stopped:
            eta = "stopped"
        else:
            eta = "done" if final or self.done >= self.total else f"eta {left:.0f} s"
        self.console.print(
            f"{self.description}: {self.done}/{self.total} {self.unit}s "
            f"({100 * self.done / max(self.total, 1):.0f} %), {rate:.1f} {self.unit}/s, {eta}",
            highlight=False,
            soft_wrap=True,
        )

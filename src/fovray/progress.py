"""Progress of long CLI work on stderr, with an estimate of the time left.

On a terminal: a tqdm bar (when tqdm is installed). Elsewhere (a log file, CI, a pipe): plain
lines, at most one every `every_s` seconds and one at the end, so logs stay short (`plain=False`:
none, for commands whose output is a table a log reader wants alone). The one progress bar of
every command (bench, sweep, sweep --motion, video).
"""

from __future__ import annotations

import sys
import time


def _duration(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.1f} min"


class Progress:
    """Counts steps of `total`; `wrap(iterable)` advances one step each time the next item is
    taken (the previous one is then done)."""

    def __init__(self, total: int, desc: str, unit: str, *, file=None, enabled: bool = True,
                 every_s: float = 10.0, clock=time.monotonic, initial: int = 0, plain: bool = True):
        self.total, self.desc, self.unit = int(total), desc, unit
        self.file = sys.stderr if file is None else file
        self.enabled = enabled and self.file is not None
        self.every_s, self.clock = float(every_s), clock
        self.done = self.initial = int(initial)  # steps done before this run (a resumed sweep)
        self.t0 = self.last = clock()
        self.bar = None
        tty = self.enabled and _isatty(self.file)
        self.plain = plain and not tty
        if tty:
            try:
                from tqdm import tqdm
            except ImportError:
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(total=self.total, initial=self.done, desc=f"fovray {desc}", unit=unit, file=self.file,
                                leave=False)

    def estimate_left(self) -> float | None:
        if self.done <= self.initial:
            return None
        return (self.clock() - self.t0) / (self.done - self.initial) * (self.total - self.done)

    def line(self) -> str:
        elapsed = self.clock() - self.t0
        left = self.estimate_left()
        tail = "" if left is None or self.done >= self.total else f", about {_duration(left)} left"
        return f"fovray: {self.desc}: {self.done}/{self.total} {self.unit}s, {_duration(elapsed)}{tail}"

    def step(self, label: str = "") -> None:
        from .interrupts import check

        check()  # a Ctrl-C that a library swallowed ends the run at the next step
        self.done += 1
        if not self.enabled:
            return
        if self.bar is not None:
            if label:
                self.bar.set_postfix_str(label, refresh=False)
            self.bar.update(1)
            return
        if not self.plain:
            return
        now = self.clock()
        if now - self.last >= self.every_s or self.done >= self.total:
            self.last = now
            print(self.line(), file=self.file, flush=True)

    def wrap(self, items):
        for k, item in enumerate(items):
            if k:
                self.step()
            yield item
        self.step()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _isatty(f) -> bool:
    try:
        return f.isatty()
    except (AttributeError, ValueError):
        return False

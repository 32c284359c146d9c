"""Progress of the frame stage: a tqdm bar on a terminal, plain log lines otherwise.

A bar full of carriage returns is noise in a CI log or a file, so when the stream is
not a terminal the same information (done/total, rate, ETA) is printed as one line
every ``LOG_EVERY_SECONDS`` and at the end.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

LOG_EVERY_SECONDS = 5.0


class Progress:
    """Counts frames done out of ``total``; ``initial`` were done by an earlier run."""

    def __init__(self, total: int, initial: int = 0, stream: TextIO | None = None) -> None:
        self.stream = stream or sys.stdout
        self.total = total
        self.done = initial
        self._initial = initial
        self._start = time.monotonic()
        self._last_log = self._start
        self._logged = initial
        self._bar = None
        if self.stream.isatty():
            from tqdm import tqdm

            self._bar = tqdm(total=total, initial=initial, unit="frame", file=self.stream,
                             dynamic_ncols=True, desc="label")

    def advance(self, frames: int) -> None:
        self.done += frames
        if self._bar is not None:
            self._bar.update(frames)
            return
        now = time.monotonic()
        if now - self._last_log >= LOG_EVERY_SECONDS:
            self._last_log = now
            self._log(now)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        elif self._logged != self.done:
            self._log(time.monotonic())

    def _log(self, now: float) -> None:
        self._logged = self.done
        elapsed = max(now - self._start, 1e-9)
        rate = (self.done - self._initial) / elapsed
        remaining = self.total - self.done
        eta = f"{remaining / rate:.0f} s" if rate > 0 else "unknown"
        percent = 100.0 * self.done / self.total if self.total else 100.0
        print(f"label: {self.done}/{self.total} frames ({percent:.0f}%), "
              f"{rate:.2f} frames/s, ETA {eta}", file=self.stream, flush=True)

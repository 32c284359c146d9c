"""The clock of the exact engine's time limits: CPU time of the calling thread.

Whether a query finishes within its limit then depends on the work it needs, not on
what else runs on the machine (or in the service's other threads), so the same question
gets the same kind of answer, exact or bracket, on a busy machine and on an idle one.
"""

from __future__ import annotations

import time

from credal.inference.errors import OutOfTime


def now() -> float:
    """Seconds of CPU this thread has used: what deadlines are measured in."""
    return time.thread_time()


def check(deadline: float | None) -> None:
    """``OutOfTime`` once ``now()`` has passed ``deadline`` (None: no limit)."""
    if deadline is not None and now() > deadline:
        raise OutOfTime("exact inference ran out of time")

"""Approximate-time pairing of a recording's streams: camera images, detections records
and odometry, by their stamps, as message_filters' ApproximateTime policy pairs ROS
topics.

The rules (docs/datasets.md, "How messages become frames"):

* every image is a frame, at the image's stamp;
* each detections record chooses the image nearest its stamp within the slop (ties: the
  earlier image); an image chosen by several records keeps the nearest (ties: the
  earlier record); a record that keeps no image is a frame of its own, at its stamp;
* a frame's odometry is interpolated in SE(2) at the frame's stamp between the odometry
  messages just before and just after it when both are within the slop, else it is
  the nearer of the two if that one is within the slop, else the frame has none.

Messages come in the order a bag stores them (log time), each with its own stamp;
frames leave in stamp order as soon as they are settled: every stream's latest stamp
has passed the frame's reach (message_filters too assumes each topic's stamps grow) or
the stream has ended. A frame is also settled once ``horizon`` of log time has passed
since its message arrived, so a stream that stops early cannot hold every later message
in memory: what is buffered is bounded by the slop, the horizon and the rates.
"""

from __future__ import annotations

import bisect
import itertools
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any, Literal

from mapping.errors import MapInputError
from mapping.frame import Pose

Kind = Literal["odometry", "image", "record"]
DEFAULT_SLOP = 0.1
"""Seconds; message_filters' usual choice for camera and odometry topics."""
DEFAULT_HORIZON = 2.0
"""Seconds of log time a message waits for its partners at most: far more than a
detector's latency, far less than a recording."""
NS = 1_000_000_000


@dataclass(frozen=True)
class Message:
    """One message of a stream: its stamp and arrival (log time), both in nanoseconds,
    and what it carries (a ``Pose`` for odometry, anything for images and records)."""

    kind: Kind
    stamp: int
    arrival: int
    value: Any


@dataclass(frozen=True)
class Synced:
    """A frame of the recording: its stamp, its image and/or record, its odometry.

    ``odometry`` is None when no odometry message is within the slop; ``odometry_gap`` then
    says how far (seconds) the nearest one is, or None when there is none at all."""

    stamp: int
    image: Message | None
    record: Message | None
    odometry: Pose | None
    odometry_gap: float | None = None


def synchronise(
    messages: Iterable[Message], slop: float = DEFAULT_SLOP,
    horizon: float = DEFAULT_HORIZON, streams: Iterable[Kind] = ("odometry", "image", "record"),
) -> Iterator[Synced]:
    """The frames of ``messages`` (module docstring), one at a time, in stamp order.
    ``streams`` are the kinds the recording has: a frame waits only for those."""
    if not slop >= 0.0 or not horizon > 0.0:
        raise MapInputError(f"slop must be >= 0 and horizon > 0, got {slop} and {horizon}")
    pairing = _Pairing(round(slop * NS), round(horizon * NS), frozenset(streams))
    for message in messages:
        yield from pairing.push(message)
    yield from pairing.finish()


def interpolate(a: Pose, b: Pose, fraction: float) -> Pose:
    """The pose ``fraction`` of the way from ``a`` to ``b`` on SE(2)'s geodesic: a moved
    by that share of the constant twist that takes it to b (the heading turns the short
    way round)."""
    import gtsam

    start = gtsam.Pose2(*a)
    step = gtsam.Pose2.Logmap(start.between(gtsam.Pose2(*b)))
    pose = start.compose(gtsam.Pose2.Expmap(fraction * step))
    return (float(pose.x()), float(pose.y()), float(pose.theta()))


@dataclass(eq=False)
class _Record:
    message: Message
    decided: bool = False
    choice: _Image | None = None


@dataclass(eq=False)
class _Image:
    message: Message
    resolved: bool = False
    kept: _Record | None = None
    chosen_by: list[_Record] = field(default_factory=list)


class _Pairing:
    """The buffers of ``synchronise``: odometry by stamp, images and records waiting."""

    def __init__(self, slop: int, horizon: int, streams: frozenset[Kind]) -> None:
        self.slop = slop
        self.horizon = horizon
        self.odometry: list[tuple[int, int, Pose]] = []  # (stamp, sequence, pose)
        self.images: list[_Image] = []  # by stamp
        self.records: list[_Record] = []  # by stamp; records not kept by an image
        self.latest: dict[Kind, int] = {}  # each stream's largest stamp so far
        self.open = set(streams)  # streams that may still bring messages
        self.clock = 0  # the latest arrival
        self.sequence = itertools.count()

    # -- input --------------------------------------------------------------------------
    def push(self, message: Message) -> list[Synced]:
        self.clock = max(self.clock, message.arrival)
        self.latest[message.kind] = max(self.latest.get(message.kind, message.stamp),
                                        message.stamp)
        if message.kind == "odometry":
            entry: tuple[int, int, Pose] = (message.stamp, next(self.sequence), message.value)
            bisect.insort(self.odometry, entry, key=_stamp_and_sequence)
        elif message.kind == "image":
            image = _Image(message)
            bisect.insort(self.images, image, key=lambda i: i.message.stamp)
        else:
            bisect.insort(self.records, _Record(message), key=lambda r: r.message.stamp)
        return self._emit(final=False)

    def finish(self) -> list[Synced]:
        self.open.clear()
        return self._emit(final=True)

    # -- settling -----------------------------------------------------------------------
    def _passed(self, kind: Kind, stamp: int) -> bool:
        """No message of ``kind`` with a stamp at or below ``stamp`` is still to come."""
        return kind not in self.open or self.latest.get(kind, -1) > stamp

    def _forced(self, message: Message) -> bool:
        return self.clock - message.arrival > self.horizon

    def _decide(self, record: _Record, final: bool) -> bool:
        """Let the record choose its image, once every image in its reach has come."""
        if record.decided:
            return True
        stamp = record.message.stamp
        if not (final or self._forced(record.message)
                or self._passed("image", stamp + self.slop)):
            return False
        reach = [i for i in self.images if not i.resolved
                 and abs(i.message.stamp - stamp) <= self.slop]
        record.choice = min(reach, key=lambda i: (abs(i.message.stamp - stamp),
                                                   i.message.stamp), default=None)
        if record.choice is not None:
            record.choice.chosen_by.append(record)
        record.decided = True
        return True

    def _resolve(self, image: _Image, final: bool) -> bool:
        """Give the image the nearest of the records that chose it, once all records in
        its reach have come and chosen."""
        if image.resolved:
            return True
        stamp = image.message.stamp
        forced = final or self._forced(image.message)
        if not (forced or self._passed("record", stamp + self.slop)):
            return False
        reach = [r for r in self.records if abs(r.message.stamp - stamp) <= self.slop]
        if not all(self._decide(r, forced) for r in reach):
            return False
        image.kept = min(image.chosen_by, key=lambda r: (abs(r.message.stamp - stamp),
                                                          r.message.stamp), default=None)
        if image.kept is not None:
            self.records.remove(image.kept)
        image.resolved = True
        return True

    # -- output -------------------------------------------------------------------------
    def _emit(self, final: bool) -> list[Synced]:
        """Every frame settled now, in stamp order: the earliest waiting one first."""
        out: list[Synced] = []
        while self.images or self.records:
            image = self.images[0] if self.images else None
            record = self.records[0] if self.records else None
            if image is not None and (record is None
                                      or image.message.stamp <= record.message.stamp):
                step = self._image_frame(image, final)
            elif record is not None:
                step = self._record_frame(record, final)
            else:  # the loop's condition: an image or a record waits
                break
            if step is _WAIT:
                break
            if isinstance(step, Synced):
                out.append(step)
        self._forget_odometry()
        return out

    def _image_frame(self, image: _Image, final: bool) -> Synced | object:
        if not self._resolve(image, final) or not self._odometry_known(image.message, final):
            return _WAIT
        self.images.pop(0)
        kept = image.kept.message if image.kept is not None else None
        return Synced(image.message.stamp, image.message, kept,
                      *self._odometry_at(image.message.stamp))

    def _record_frame(self, record: _Record, final: bool) -> Synced | object:
        if not self._decide(record, final):
            return _WAIT
        if record.choice is not None and not self._resolve(record.choice, final):
            return _WAIT
        if record.choice is not None and record.choice.kept is record:
            return _KEPT  # it leaves with its image, at the image's stamp
        if not self._odometry_known(record.message, final):
            return _WAIT
        self.records.pop(0)
        return Synced(record.message.stamp, None, record.message,
                      *self._odometry_at(record.message.stamp))

    def _odometry_known(self, message: Message, final: bool) -> bool:
        return (final or self._forced(message)
                or self._passed("odometry", message.stamp + self.slop))

    def _odometry_at(self, stamp: int) -> tuple[Pose | None, float | None]:
        """(pose, None) when odometry is within the slop, else (None, seconds to the
        nearest odometry message, or None when there is none)."""
        after = bisect.bisect_left(self.odometry, stamp, key=lambda entry: entry[0])
        if after < len(self.odometry) and self.odometry[after][0] == stamp:
            return self.odometry[after][2], None
        near = []  # (gap, stamp, pose) of the messages just before and just after
        if after > 0:
            t, _, pose = self.odometry[after - 1]
            near.append((stamp - t, t, pose))
        if after < len(self.odometry):
            t, _, pose = self.odometry[after]
            near.append((t - stamp, t, pose))
        inside = [entry for entry in near if entry[0] <= self.slop]
        if len(inside) == 2:
            (_, t0, a), (_, t1, b) = inside
            return interpolate(a, b, (stamp - t0) / (t1 - t0)), None
        if inside:
            return inside[0][2], None
        return None, (min(gap for gap, _, _ in near) / NS if near else None)

    def _forget_odometry(self) -> None:
        """Drop the odometry no frame to come can reach, but the newest such message."""
        reach = [i.message.stamp for i in self.images]
        reach += [r.message.stamp for r in self.records]
        for kind in ("image", "record"):
            if kind in self.open:
                if kind not in self.latest:
                    return  # a stream that has not started may reach any stamp
                reach.append(self.latest[kind])
        if not reach:
            return
        floor = min(reach) - self.slop
        first_kept = bisect.bisect_left(self.odometry, floor, key=lambda entry: entry[0]) - 1
        if first_kept > 0:
            del self.odometry[:first_kept]


_WAIT = object()
"""The earliest frame is not settled yet."""
_KEPT = object()
"""The earliest record was kept by its image, a later frame."""


def _stamp_and_sequence(entry: tuple[int, int, Pose]) -> tuple[int, int]:
    return entry[0], entry[1]

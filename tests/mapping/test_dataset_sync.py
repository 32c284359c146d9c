"""Approximate-time pairing (``mapping.dataset.sync``) against an offline oracle.

The oracle sees every message at once and applies the documented rules directly (each
record picks its nearest image within the slop, each image keeps its nearest chooser,
odometry interpolated between its neighbours); the streaming pairing must give the same
frames from messages in arrival order, while holding only a few of them.
"""

from __future__ import annotations

import math

import gtsam
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapping.dataset.sync import NS, Message, interpolate, synchronise

SLOP = round(0.1 * NS)


def twist_pose(t: float) -> tuple[float, float, float]:
    """The robot under a constant twist (0.4 m/s forward, 0.7 rad/s): SE(2)'s geodesic."""
    pose = gtsam.Pose2(1.0, -2.0, 3.0).compose(gtsam.Pose2.Expmap(np.array([0.4, 0.0, 0.7]) * t))
    return (pose.x(), pose.y(), pose.theta())


def test_interpolation_is_exact_on_a_constant_twist() -> None:
    for t0, t1, t in ((0.0, 0.1, 0.03), (2.0, 2.5, 2.49), (5.0, 5.1, 5.0)):
        got = interpolate(twist_pose(t0), twist_pose(t1), (t - t0) / (t1 - t0))
        np.testing.assert_allclose(got, twist_pose(t), atol=1e-12)


def test_interpolation_turns_the_short_way_through_pi() -> None:
    x, y, theta = interpolate((0.0, 0.0, 3.1), (0.0, 0.0, -3.1), 0.5)
    assert (x, y) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert abs(theta) == pytest.approx(math.pi, abs=1e-9)


# -- the oracle ------------------------------------------------------------------------

def oracle(messages: list[Message], slop: int) -> list[tuple]:
    """(stamp, image arrival, record arrival, odometry) per frame, from all messages."""
    images = [m for m in messages if m.kind == "image"]
    records = [m for m in messages if m.kind == "record"]
    odometry = sorted((m for m in messages if m.kind == "odometry"), key=lambda m: m.stamp)
    chosen: dict[int, list[Message]] = {}
    for r in records:
        reach = [i for i in images if abs(i.stamp - r.stamp) <= slop]
        if reach:
            best = min(reach, key=lambda i: (abs(i.stamp - r.stamp), i.stamp))
            chosen.setdefault(id(best), []).append(r)
    kept = {id(i): min(chosen[id(i)], key=lambda r: (abs(r.stamp - i.stamp), r.stamp))
            for i in images if id(i) in chosen}
    kept_ids = {id(r) for r in kept.values()}
    frames = [(i.stamp, 0, i, kept.get(id(i))) for i in images]
    frames += [(r.stamp, 1, None, r) for r in records if id(r) not in kept_ids]
    frames.sort(key=lambda f: (f[0], f[1]))
    return [(stamp, image.arrival if image else None, record.arrival if record else None,
             odometry_at(odometry, stamp, slop)) for stamp, _, image, record in frames]


def odometry_at(odometry: list[Message], stamp: int, slop: int):
    exact = [m for m in odometry if m.stamp == stamp]
    if exact:
        return exact[0].value
    before = [m for m in odometry if m.stamp < stamp]
    after = [m for m in odometry if m.stamp > stamp]
    near = ([before[-1]] if before else []) + ([after[0]] if after else [])
    inside = [m for m in near if abs(m.stamp - stamp) <= slop]
    if len(inside) == 2:
        a, b = inside
        return interpolate(a.value, b.value, (stamp - a.stamp) / (b.stamp - a.stamp))
    return inside[0].value if inside else None


def streamed(messages: list[Message], slop: int) -> list[tuple]:
    return [(s.stamp, s.image.arrival if s.image else None,
             s.record.arrival if s.record else None, s.odometry)
            for s in synchronise(messages, slop / NS, horizon=1e6)]


def same(a: list[tuple], b: list[tuple]) -> bool:
    if len(a) != len(b):
        return False
    for x, y in zip(a, b, strict=True):
        if x[:3] != y[:3] or (x[3] is None) != (y[3] is None):
            return False
        if x[3] is not None and not np.allclose(x[3], y[3], atol=1e-9):
            return False
    return True


# -- recordings -----------------------------------------------------------------------

def recording(seed: int, seconds: float = 20.0, camera_hz: tuple[float, float] = (3.0, 5.0),
              record_delay: float = 0.035, drop: float = 0.1, stamp_offset: float = 0.0,
              latency: float = 0.02) -> list[Message]:
    """Odometry at 10 Hz with jitter, a camera at 3-5 Hz, a detector whose record (stamped
    with its image's stamp) arrives ``record_delay`` after the image and skips ``drop``
    of them; header stamps run ``latency`` (plus jitter) before log time."""
    rng = np.random.default_rng(seed)
    messages: list[Message] = []
    t = 0.0
    while t < seconds:
        stamp = round((t + stamp_offset) * NS)
        messages.append(Message("odometry", stamp, round((t + latency + rng.uniform(0, 0.01))
                                                         * NS), twist_pose(t)))
        t += 0.1 + rng.normal(0.0, 0.004)
    t = 0.05
    while t < seconds:
        stamp = round((t + stamp_offset) * NS)
        arrival = t + latency + rng.uniform(0, 0.02)
        messages.append(Message("image", stamp, round(arrival * NS), f"image {t:.3f}"))
        if rng.random() >= drop:
            messages.append(Message("record", stamp, round((arrival + record_delay) * NS),
                                    {"timestamp": stamp / NS}))
        t += 1.0 / rng.uniform(*camera_hz)
    return sorted(messages, key=lambda m: m.arrival)


@pytest.mark.parametrize("seed", range(5))
def test_a_realistic_recording_pairs_every_image_with_its_record(seed: int) -> None:
    messages = recording(seed)
    frames = list(synchronise(messages))
    images = [m for m in messages if m.kind == "image"]
    records = {m.stamp: m for m in messages if m.kind == "record"}
    assert [f.image for f in frames] == sorted(images, key=lambda m: m.stamp)
    assert all(f.record is records.get(f.stamp) for f in frames)
    assert same(streamed(messages, SLOP), oracle(messages, SLOP))
    odometry = np.array([m.stamp for m in messages if m.kind == "odometry"])
    for frame in frames:
        t = frame.stamp / NS
        error = np.hypot(*np.subtract(frame.odometry[:2], twist_pose(t)[:2]))
        before, after = odometry[odometry <= frame.stamp], odometry[odometry >= frame.stamp]
        if len(before) and len(after) and max(frame.stamp - before[-1],
                                              after[0] - frame.stamp) <= SLOP:
            assert error < 1e-9, "interpolation on a constant twist is exact"
        else:  # the nearer message alone: off by the distance driven since
            gap = min(abs(odometry - frame.stamp)) / NS
            assert error <= 0.4 * gap + 1e-9


def test_records_stamped_by_the_detector_s_clock_pair_with_the_nearest_image() -> None:
    """Records stamped 35 ms after their image (the detector's own clock): still within
    the slop of their image and nearer to it than to any other."""
    base = recording(7, drop=0.0)
    shifted = [Message("record", m.stamp + round(0.035 * NS), m.arrival, m.value)
               if m.kind == "record" else m for m in base]
    frames = list(synchronise(shifted))
    assert all(f.image is not None and f.record is not None for f in frames)
    assert all(f.record.stamp - f.image.stamp == round(0.035 * NS) for f in frames)


def test_nearest_record_wins_an_image_and_the_other_is_a_frame_of_its_own() -> None:
    odometry = [Message("odometry", t * SLOP // 2, t * SLOP // 2, (float(t), 0.0, 0.0))
                for t in range(40)]
    image = Message("image", 10 * SLOP, 10 * SLOP, "image")
    near = Message("record", 10 * SLOP + SLOP // 4, 10 * SLOP + SLOP // 4, "near")
    far = Message("record", 10 * SLOP - SLOP // 2, 10 * SLOP + SLOP, "far")
    messages = sorted([*odometry, image, near, far], key=lambda m: m.arrival)
    frames = list(synchronise(messages, SLOP / NS))
    assert [(f.image, f.record) for f in frames] == [(None, far), (image, near)]
    assert same(streamed(messages, SLOP), oracle(messages, SLOP))


def test_without_odometry_in_reach_a_frame_says_how_far_the_nearest_is() -> None:
    messages = [Message("odometry", 0, 0, (0.0, 0.0, 0.0)),
                Message("image", NS, NS, "late image"),
                Message("odometry", 3 * NS, 3 * NS, (1.0, 0.0, 0.0))]
    (frame,) = synchronise(messages)
    assert frame.odometry is None and frame.odometry_gap == pytest.approx(1.0)
    (alone,) = synchronise([Message("image", 0, 0, "no odometry at all")])
    assert alone.odometry is None and alone.odometry_gap is None


def test_at_the_ends_the_nearer_odometry_within_the_slop_is_taken() -> None:
    messages = [Message("image", 0, 0, "first"),
                Message("odometry", SLOP // 2, SLOP // 2, (5.0, 0.0, 0.0)),
                Message("odometry", 3 * SLOP, 3 * SLOP, (6.0, 0.0, 0.0))]
    (frame,) = synchronise(messages, SLOP / NS)
    assert frame.odometry == (5.0, 0.0, 0.0)


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 10_000), drop=st.floats(0.0, 0.9),
       delay=st.floats(0.0, 0.3), hz=st.floats(2.0, 30.0))
def test_streaming_equals_the_oracle(seed: int, drop: float, delay: float, hz: float) -> None:
    """Any camera rate (several images within the slop at 30 Hz), any detector delay,
    dropped records, records stamped off their images: the stream pairs as the oracle
    does. Each stream's stamps grow, as the pairing assumes (as message_filters does)."""
    rng = np.random.default_rng(seed)
    messages = recording(seed, seconds=4.0, camera_hz=(hz, hz * 1.2), record_delay=delay,
                         drop=drop)
    records = [m for m in messages if m.kind == "record"]
    stamps = iter(sorted(m.stamp + round(rng.normal(0, 0.03) * NS) for m in records))
    jittered = [Message("record", next(stamps), m.arrival, m.value)
                if m.kind == "record" else m for m in messages]
    assert same(streamed(jittered, SLOP), oracle(jittered, SLOP))


class Counting:
    """An iterator over messages that counts how many have been read."""

    def __init__(self, messages: list[Message]) -> None:
        self.messages = messages
        self.read = 0

    def __iter__(self):
        for message in self.messages:
            self.read += 1
            yield message


@pytest.mark.parametrize("stop_records_at", [None, 30.0])
def test_frames_leave_while_the_recording_is_read(stop_records_at: float | None) -> None:
    """A frame leaves a few messages after its own: the pairing holds a bounded window
    of a long recording, also when the detector stops halfway (then the horizon bounds
    the wait)."""
    messages = recording(3, seconds=60.0)
    if stop_records_at is not None:
        messages = [m for m in messages if m.kind != "record"
                    or m.arrival < stop_records_at * NS]
    position = {id(m): i for i, m in enumerate(messages)}
    source = Counting(messages)
    lag = []
    for frame in synchronise(source):
        lag.append(source.read - position[id(frame.image or frame.record)])
    assert len(lag) == sum(m.kind == "image" for m in messages)
    # about 18 messages a second: a dropped record or two keep a frame waiting for the
    # next record (a third of a second each), a stopped detector for the 2 s horizon
    limit = 20 if stop_records_at is None else 45
    assert max(lag) <= limit

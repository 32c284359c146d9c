"""Reader and writer of map snapshots: UTF-8 JSON, ``format`` and ``version`` fields first.

A snapshot is the whole filter state (labels, settings, the generator's state, the
normal draws, the frames as ``mapping.frame_json`` records, the anchored language
evidence, the prior cache, the regions' state with their contents' sums as they are,
the particles' map states, each once however many particles share it, with its closures,
its update list a column per field and its Gaussian as float64 bytes, and per particle
its weight and state), so that restoring it and feeding the later observations gives
exactly the state a full replay gives. Restoring rebuilds each state's covariance columns
from its stored Gaussian and replays only iSAM2's batches (iSAM2 has no serialised form),
the batches states share at their start once. Anything malformed raises ``SnapshotError``
naming the field. Other versions are refused (versions 1 and 2 hold regions of an earlier
region model; version 3 a region's evidence re-added in stop order, which differs in its
last bits from the live sums; version 5 no Gaussian): the service then rebuilds the map
from its log, as it does for any snapshot it cannot use. What is stored and why:
docs/design.md §6.13.
"""

from __future__ import annotations

import base64
import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields, is_dataclass
from typing import Any

import gtsam
import numpy as np

from mapping.errors import MappingError
from mapping.filter import FilterSettings
from mapping.frame import Frame
from mapping.frame_json import frame_from_record, frame_to_record
from mapping.gaussian import PoseGaussian, read_only
from mapping.language_anchoring import AnchoredEvidence
from mapping.particle import MapState, Particle, PoseUpdate
from mapping.sighting import Instance, Sighting
from mapping.solver import PoseSolver, is_sync, isam_after, isam_parameters, sync
from ontology.errors import InputError

FORMAT = "credalmap.topological-map"
VERSION = 6
READABLE_VERSIONS = (6,)


class SnapshotError(MappingError, InputError):
    """A snapshot that cannot be restored: corrupt, another format or version, or made
    for other labels or settings. The message says which field and why."""


@dataclass(frozen=True)
class FilterState:
    """Everything a snapshot holds, as live objects."""

    labels: tuple[str, ...]
    settings: FilterSettings
    rng_state: Mapping[str, Any]
    standard_normals: np.ndarray
    frames: list[Frame]
    language: tuple[AnchoredEvidence, ...]
    prior: dict[Sighting, np.ndarray]
    particles: list[Particle]
    regions: dict[str, Any]
    """``Regions.state()``, JSON types."""


# -- writing ---------------------------------------------------------------------------
def dumps(state: FilterState) -> bytes:
    """The state as one JSON document, encoded a frame and a particle at a time: a call of
    the C encoder holds the interpreter lock until it returns, and the service snapshots
    a map while its other threads answer readers, so no call encodes the whole map
    (docs/design.md §8.10)."""
    head = {
        "format": FORMAT,
        "version": VERSION,
        "labels": list(state.labels),
        "settings": asdict(state.settings),
        "rng": state.rng_state,
        "standard_normals": state.standard_normals.tolist(),
        "language": [asdict(item) for item in state.language],
        "prior": [{"objects": _sighting_json(sighting), "bounds": bounds.tolist()}
                  for sighting, bounds in state.prior.items()],
        "regions": state.regions,
    }
    shared: dict[int, int] = {}  # id of a particle's state -> its index in "states"
    states: list[MapState] = []
    for particle in state.particles:
        if id(particle.state) not in shared:
            shared[id(particle.state)] = len(states)
            states.append(particle.state)
    head["particles"] = [{"log_weight": p.log_weight, "state": shared[id(p.state)]}
                         for p in state.particles]
    frames = ",".join(_encoded(_frame_json(frame)) for frame in state.frames)
    encoded_states = ",".join(_encoded(_state_json(s)) for s in states)
    return (f'{_encoded(head)[:-1]},"frames":[{frames}],"states":[{encoded_states}]}}'
            ).encode()


def _encoded(document: dict[str, Any]) -> str:
    return json.dumps(document, allow_nan=False, separators=(",", ":"))


def _frame_json(frame: Frame) -> dict[str, Any]:
    record = frame_to_record(frame)
    if isinstance(frame.image, bytes):
        record["image"] = {"base64": base64.b64encode(frame.image).decode("ascii")}
    return record


def _sighting_json(sighting: Sighting) -> list[list[Any]]:
    """Per concept ``[name, count]`` when its instances are sure, else ``[name, count,
    likelihoods]`` with one ``[low, high]`` or null per instance."""
    entries = []
    for name, count in sighting.counts.items():
        likelihoods = [None if b is None else list(b) for n, b in sighting.instances
                       if n == name]
        entries.append([name, count] if all(b is None for b in likelihoods)
                       else [name, count, likelihoods])
    return entries


def _state_json(state: MapState) -> dict[str, Any]:
    """A map state: its loop closures and its pose updates a column each, the poses
    flattened (three numbers per update; an update without an initial estimate has
    zeros there and ``has_initial`` 0), and its Gaussian (``_gaussian_json``)."""
    updates = state.pose_updates
    return {
        "gaussian": _gaussian_json(state.solver),
        "loop_closures": [list(edge) for edge in state.loop_closures],
        "first": [u.first for u in updates],
        "second": [u.second for u in updates],
        "measured": [v for u in updates for v in u.measured],
        "sigmas": [v for u in updates for v in u.sigmas],
        "has_initial": [int(u.initial is not None) for u in updates],
        "initial": [v for u in updates for v in (u.initial or (0.0, 0.0, 0.0))],
    }


_GAUSSIAN_ARRAYS = ("point", "delta", "marginals", "jacobians")


def _gaussian_json(solver: PoseSolver) -> dict[str, Any]:
    """The state's Gaussian before its trailing loop closures (``before_closures``): its
    point, δ, marginals and factors' Jacobians, each as little-endian float64 bytes in
    base64 (bit for bit, and a tenth of the time decimal text takes), with their
    SHA-256, and the solver's synced count. Restoring from it skips re-running the
    updates through the Gaussian, which is most of a restore (docs/design.md §6.13)."""
    gaussian = solver.gaussian.before_closures()
    arrays = (gaussian.point, gaussian.delta, gaussian.marginals,
              np.concatenate([jacobian.ravel() for _, jacobian in gaussian.factors]))
    raw = [np.ascontiguousarray(a, dtype="<f8").tobytes() for a in arrays]
    return {**{name: base64.b64encode(data).decode("ascii")
               for name, data in zip(_GAUSSIAN_ARRAYS, raw, strict=True)},
            "sha256": hashlib.sha256(b"".join(raw)).hexdigest(), "synced": solver.synced}


# -- reading ---------------------------------------------------------------------------
def loads(data: bytes) -> FilterState:
    """The state in ``data``; SnapshotError (from the cause) for anything malformed."""
    try:
        document = json.loads(data)
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise SnapshotError(f"snapshot is not UTF-8 JSON: {error}") from error
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise SnapshotError(f"not a map snapshot: the 'format' field must be {FORMAT!r}")
    if document.get("version") not in READABLE_VERSIONS:
        raise SnapshotError(f"snapshot version {document.get('version')!r} is not supported "
                            f"(this build reads version {VERSION}; earlier ones lack state it "
                            "restores exactly: rebuild the map from its observations)")
    field = "labels"
    try:
        labels = tuple(_strings(document["labels"]))
        field = "settings"
        settings = _settings(document["settings"])
        field = "rng"
        rng_state = document["rng"]
        np.random.default_rng().bit_generator.state = rng_state  # validates it
        field = "standard_normals"
        normals = _floats(document["standard_normals"], (settings.monte_carlo_samples, 2))
        frames = []
        for i, item in enumerate(document["frames"]):
            field = f"frames[{i}]"
            frames.append(_frame(item, i))
        language = []
        for i, item in enumerate(document["language"]):
            field = f"language[{i}]"
            language.append(_anchored(item, len(frames), len(labels)))
        prior = {}
        for i, item in enumerate(document["prior"]):
            field = f"prior[{i}]"
            prior[_sighting(item["objects"])] = _floats(item["bounds"], (len(labels), 2))
        chains, gaussians = [], []
        for i, item in enumerate(document["states"]):
            field = f"states[{i}]"
            chains.append(_chain(item, len(frames)))
            field = f"states[{i}].gaussian"
            gaussians.append(_stored_gaussian(item["gaussian"], chains[-1][0]))
        field = "states"
        states = [_state(updates, closures, stored, isam) for (updates, _, closures), stored, isam
                  in zip(chains, gaussians, _isams([(u, k) for u, k, _ in chains]),
                         strict=True)]
        for i, map_state in enumerate(states):
            if map_state.node_count != len(frames):
                raise SnapshotError(f"snapshot field states[{i}]: the updates make "
                                    f"{map_state.node_count} nodes, not {len(frames)}")
        particles = []
        for i, item in enumerate(document["particles"]):
            field = f"particles[{i}]"
            particles.append(_particle(item, states))
        field = "regions"
        regions = document["regions"]
        if not isinstance(regions, dict):
            raise SnapshotError("expected an object")
    except (KeyError, TypeError, ValueError, IndexError, AttributeError, RuntimeError) as error:
        # RuntimeError: gtsam refusing the updates (a factor on a node never initialised)
        raise SnapshotError(f"snapshot field {field}: {type(error).__name__}: {error}") from error
    if len(particles) != settings.particles:
        raise SnapshotError(f"snapshot field particles: {len(particles)} particles, "
                            f"settings say {settings.particles}")
    return FilterState(labels, settings, rng_state, normals, frames, tuple(language), prior,
                       particles, regions)


def _settings(item: dict[str, Any], kind: type = FilterSettings) -> Any:
    """A settings dataclass from its ``asdict``: every field, nested settings alike."""
    names = {f.name: f for f in fields(kind)}
    if not isinstance(item, dict) or set(item) != set(names):
        raise SnapshotError(f"{kind.__name__} fields must be {sorted(names)}, got "
                            f"{sorted(item) if isinstance(item, dict) else item!r}")
    values: dict[str, Any] = {}
    for name, value in item.items():
        default = getattr(kind(), name)
        if is_dataclass(default):
            values[name] = _settings(value, type(default))
        else:
            values[name] = tuple(value) if isinstance(value, list) else value
    return kind(**values)


def _frame(item: dict[str, Any], index: int) -> Frame:
    if item["index"] != index:
        raise SnapshotError(f"index {item['index']} out of order")
    image = item.get("image")
    if isinstance(image, dict):  # bytes as base64; a path as {"path": ...} reads too
        image = base64.b64decode(image["base64"], validate=True) if "base64" in image \
            else str(image["path"])
    return frame_from_record({**item, "image": None}, image=image)


def _sighting(entries: list[Any]) -> Sighting:
    """A sighting from ``_sighting_json``'s entries."""
    instances: list[Instance] = []
    for entry in entries:
        if len(entry) == 2:
            instances += [(str(entry[0]), None)] * int(entry[1])
            continue
        name, count, likelihoods = entry
        found = _likelihoods(likelihoods)
        if len(found) != int(count):
            raise SnapshotError(f"{name!r}: {len(found)} likelihoods for a count of {count}")
        instances += [(str(name), b) for b in found]
    return Sighting(tuple(instances))


def _likelihoods(values: list[Any]) -> tuple[tuple[float, float] | None, ...]:
    """One null (sure) or finite [low, high] per instance."""
    return tuple(None if item is None else _pair(item) for item in values)


def _pair(values: Any) -> tuple[float, float]:
    pair = _floats(values, (2,))
    return (float(pair[0]), float(pair[1]))


def _anchored(item: dict[str, Any], node_count: int, label_count: int) -> AnchoredEvidence:
    nodes = tuple(_node(n, node_count) for n in item["nodes"])
    label = int(item["label"])
    weight = float(item["weight"])
    if not nodes or not 0 <= label < label_count or not (math.isfinite(weight) and weight >= 0):
        raise SnapshotError(f"bad anchored evidence {item}")
    return AnchoredEvidence(nodes, label, weight)


def _particle(item: dict[str, Any], states: Sequence[MapState]) -> Particle:
    """One particle, in the state it shares with the particles that shared it."""
    log_weight = float(item["log_weight"])
    if not math.isfinite(log_weight):
        raise SnapshotError(f"log_weight must be finite, got {log_weight}")
    index = item["state"]
    if not isinstance(index, int) or not 0 <= index < len(states):
        raise SnapshotError(f"state {index!r} is not one of 0..{len(states) - 1}")
    return Particle(states[index], log_weight)


def _state(updates: tuple[PoseUpdate, ...], closures: list[tuple[int, int]],
           stored: tuple[PoseGaussian, int], isam: tuple[gtsam.ISAM2, int]) -> MapState:
    """A state from its stored Gaussian, its trailing closures re-added as ``after``
    adds them, and its replayed iSAM2 (which must hold as many updates as it did)."""
    gaussian, synced = stored
    if isam[1] != synced:
        raise SnapshotError(f"the updates sync iSAM2 up to update {isam[1]}, the "
                            f"snapshot says {synced}")
    for update in updates[len(gaussian.factors):]:
        gaussian = gaussian.after(update)
    return MapState(PoseSolver(updates, gaussian, isam[0], synced), closures)


Chain = tuple[tuple[PoseUpdate, ...], np.ndarray, list[tuple[int, int]]]
"""A state's pose updates, the same as one row of numbers each (to compare chains
fast), and its loop closures."""


def _chain(item: dict[str, Any], node_count: int) -> Chain:
    first, second, has_initial = item["first"], item["second"], item["has_initial"]
    count = len(first)
    if len(second) != count or len(has_initial) != count:
        raise SnapshotError(f"{count} first nodes, {len(second)} second, "
                            f"{len(has_initial)} initial flags")
    measured, sigmas, initial = (_floats(item[name], (3 * count,)).reshape(count, 3)
                                 for name in ("measured", "sigmas", "initial"))
    updates = tuple(
        PoseUpdate(_node(a, node_count), None if b is None else _node(b, node_count),
                   (m[0], m[1], m[2]), (s[0], s[1], s[2]),
                   (i[0], i[1], i[2]) if flag == 1 else None)
        for a, b, flag, m, s, i in zip(first, second, has_initial, measured.tolist(),
                                       sigmas.tolist(), initial.tolist(), strict=True))
    if any(flag not in (0, 1) for flag in has_initial):
        raise SnapshotError("has_initial must be 0 or 1")
    rows = np.column_stack([np.array(first, dtype=float),
                            np.array([-1 if b is None else b for b in second], dtype=float),
                            np.array(has_initial, dtype=float), measured, sigmas, initial])
    closures = [(_node(a, node_count), _node(b, node_count)) for a, b in item["loop_closures"]]
    return updates, rows, closures


def _isams(chains: Sequence[tuple[tuple[PoseUpdate, ...], np.ndarray]]
           ) -> list[tuple[gtsam.ISAM2, int]]:
    """Each chain's iSAM2 and synced count, as ``PoseSolver.after`` leaves them (the
    same batches, so the same iSAM2 bit for bit), with the updates that chains share at
    their start replayed once: a chain starts from the iSAM2 of the earlier chain with
    which it shares the longest prefix, at the end of that prefix."""
    starts: list[tuple[int, int]] = []  # per chain: (earlier chain or -1, prefix length)
    for i, (_, rows) in enumerate(chains):
        best = (-1, 0)
        for j in range(i):
            shared = _common_prefix(rows, chains[j][1])
            if shared > best[1]:  # ties go to the earliest chain, which replayed them
                best = (j, shared)
        starts.append(best)
    kept: dict[tuple[int, int], tuple[gtsam.ISAM2, int] | None] = {
        start: None for start in starts if start[0] >= 0}
    isams = []
    for i, ((updates, _), (j, shared)) in enumerate(zip(chains, starts, strict=True)):
        # Chain j replayed its updates from starts[j][1] on, and shared exceeds that: were
        # the prefix no longer than it, chain j's own earlier chain would share it too,
        # and, earlier, would have been chosen.
        begin = (gtsam.ISAM2(isam_parameters()), 0) if j < 0 else kept[(j, shared)]
        assert begin is not None, "a chain starts from an earlier one's iSAM2"
        points = {k for c, k in kept if c == i}
        try:
            isam = _replayed_isam(updates, shared, begin, points, kept, i, in_place=True)
        except RuntimeError:  # a batch gtsam refused, in place: again, a copy per batch
            isam = _replayed_isam(updates, shared, begin, points, kept, i, in_place=False)
        isams.append(isam)
    return isams


def _replayed_isam(updates: tuple[PoseUpdate, ...], start: int,
                   begin: tuple[gtsam.ISAM2, int], points: set[int],
                   kept: dict[tuple[int, int], tuple[gtsam.ISAM2, int] | None], chain: int,
                   in_place: bool) -> tuple[gtsam.ISAM2, int]:
    """The iSAM2 of ``updates`` from ``begin``, the one after the first ``start``,
    keeping it at the ``points`` later chains go on from (in ``kept``, never changed
    after). ``in_place``: one iSAM2 of its own takes every batch (half the time of a
    copy per batch, and the same iSAM2: tested), RuntimeError if gtsam refuses one;
    else each batch goes to a copy (``isam_after``), as the live solver's do."""
    isam, synced = begin
    if in_place and start < len(updates):
        isam = gtsam.ISAM2(isam)  # begin is kept, or an earlier chain's
    for k in range(start, len(updates)):
        if k in points:
            kept[(chain, k)] = (gtsam.ISAM2(isam), synced) if in_place else (isam, synced)
        if not in_place:
            isam, synced = isam_after(isam, synced, updates, k)
        elif is_sync(updates[k]):
            sync(isam, updates[synced:k + 1])
            synced = k + 1
    if len(updates) in points:
        kept[(chain, len(updates))] = (isam, synced)
    return isam, synced


def _stored_gaussian(item: dict[str, Any], updates: tuple[PoseUpdate, ...]
                     ) -> tuple[PoseGaussian, int]:
    """The Gaussian ``_gaussian_json`` stored for a state made by ``updates``, and the
    state's synced count. Its arrays must have the shapes the updates give and the
    SHA-256 stored with them: a damaged array is refused, not restored."""
    new_nodes = [u.new_node for u in updates if u.new_node is not None]
    if not updates or updates[0].second is not None or new_nodes != list(range(len(new_nodes))):
        raise SnapshotError("the updates must start with a prior and add nodes 0, 1, 2, ...")
    last_new = max(k for k, u in enumerate(updates) if u.new_node is not None)
    nodes = len(new_nodes)
    raw = [base64.b64decode(item[name], validate=True) for name in _GAUSSIAN_ARRAYS]
    if hashlib.sha256(b"".join(raw)).hexdigest() != item["sha256"]:
        raise SnapshotError("its arrays do not have the SHA-256 stored with them")
    point, delta, marginals, jacobians = (np.frombuffer(data, dtype="<f8") for data in raw)
    factor_sizes = [3 * 3] + [3 * 6] * last_new
    if not np.all(np.isfinite(np.concatenate([point, delta, marginals, jacobians]))) or (
            len(point), len(delta), len(marginals), len(jacobians)) != (
            3 * nodes, 3 * nodes, 9 * nodes, sum(factor_sizes)):
        raise SnapshotError(f"its arrays must be finite, for {nodes} nodes and "
                            f"{last_new + 1} factors")
    ends = np.cumsum(factor_sizes)
    factors = tuple(((u.first,) if u.second is None else (u.first, u.second),
                     read_only(jacobians[end - size:end].reshape(3, -1)))
                    for u, size, end in zip(updates, factor_sizes, ends, strict=False))
    synced = item["synced"]
    if not isinstance(synced, int) or not 0 <= synced <= len(updates):
        raise SnapshotError(f"synced {synced!r} is not one of 0..{len(updates)}")
    return PoseGaussian.restored(point.reshape(nodes, 3), delta.reshape(nodes, 3),
                                 marginals.reshape(nodes, 3, 3), factors), synced


def _common_prefix(a: np.ndarray, b: np.ndarray) -> int:
    """How many first rows ``a`` and ``b`` have in common."""
    count = min(len(a), len(b))
    differ = np.flatnonzero(np.any(a[:count] != b[:count], axis=1))
    return int(differ[0]) if len(differ) else count


def _node(value: Any, node_count: int) -> int:
    if not isinstance(value, int) or not 0 <= value < node_count:
        raise SnapshotError(f"node {value!r} is not one of 0..{node_count - 1}")
    return value


def _floats(values: Any, shape: tuple[int, ...]) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.shape != shape or not np.all(np.isfinite(array)):
        raise SnapshotError(f"expected {shape} finite numbers, got shape {array.shape}")
    return array


def _strings(values: Any) -> list[str]:
    if not isinstance(values, list) or not all(isinstance(v, str) for v in values):
        raise SnapshotError("expected a list of strings")
    return values


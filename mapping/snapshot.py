"""Reader and writer of map snapshots: UTF-8 JSON, ``format`` and ``version`` fields first.

A snapshot is the whole filter state (labels, settings, the generator's state, the
normal draws, the frames as ``mapping.frame_json`` records, the anchored language
evidence, the prior cache, the regions' state, and per particle its weight, closures and
update list), so that restoring it and feeding the later observations gives exactly the
state a full replay gives. Anything malformed raises ``SnapshotError`` naming the field.
Versions 1 and 2 are refused: they hold each particle's regions of the earlier region
model, not the segmentation's state (the window, the stacks, the closure mass each stop
had), which cannot be recovered from them; the service then rebuilds the map from its
log, as it does for any snapshot it cannot use. What is stored and why: docs/design.md
§6.13.
"""

from __future__ import annotations

import base64
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields, is_dataclass
from typing import Any

import numpy as np

from mapping.errors import MappingError
from mapping.filter import FilterSettings
from mapping.frame import Frame
from mapping.frame_json import frame_from_record, frame_to_record
from mapping.language_anchoring import AnchoredEvidence
from mapping.particle import MapState, Particle, PoseUpdate
from mapping.sighting import Instance, Sighting
from mapping.solver import PoseSolver
from ontology.errors import InputError

FORMAT = "credalmap.topological-map"
VERSION = 4
READABLE_VERSIONS = (4,)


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
    frames = ",".join(_encoded(_frame_json(frame)) for frame in state.frames)
    particles = ",".join(_encoded(_particle_json(p)) for p in state.particles)
    return (f'{_encoded(head)[:-1]},"frames":[{frames}],"particles":[{particles}]}}'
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


def _particle_json(particle: Particle) -> dict[str, Any]:
    return {
        "log_weight": particle.log_weight,
        "loop_closures": [list(edge) for edge in particle.loop_closures],
        "pose_updates": [asdict(update) for update in particle.pose_updates],
    }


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
                            f"(this build reads version {VERSION}; earlier ones hold "
                            "regions of another region model: rebuild the map from its "
                            "observations)")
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
        particles: list[Particle] = []
        states: dict[tuple[PoseUpdate, ...], tuple[dict[str, Any], MapState]] = {}
        for i, item in enumerate(document["particles"]):
            field = f"particles[{i}]"
            particles.append(_particle(item, len(frames), states))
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


def _particle(
    item: dict[str, Any], node_count: int,
    states: dict[tuple[PoseUpdate, ...], tuple[dict[str, Any], MapState]],
) -> Particle:
    """One particle. Particles stored with the same state (all but the weight equal)
    share one ``MapState``, as they did, built once."""
    log_weight = float(item["log_weight"])
    if not math.isfinite(log_weight):
        raise SnapshotError(f"log_weight must be finite, got {log_weight}")
    updates = tuple(_update(u, node_count) for u in item["pose_updates"])
    stored = {key: value for key, value in item.items() if key != "log_weight"}
    if updates in states and states[updates][0] == stored:
        return Particle(states[updates][1], log_weight)
    loop_closures = [(_node(a, node_count), _node(b, node_count))
                     for a, b in item["loop_closures"]]
    state = MapState(PoseSolver.replayed(updates), loop_closures)
    if state.node_count != node_count:
        raise SnapshotError(f"the updates make {state.node_count} nodes, not {node_count}")
    states.setdefault(updates, (stored, state))
    return Particle(state, log_weight)


def _update(item: dict[str, Any], node_count: int) -> PoseUpdate:
    second = item["second"]
    initial = item["initial"]
    return PoseUpdate(_node(item["first"], node_count),
                      None if second is None else _node(second, node_count),
                      _pose(item["measured"]), _pose(item["sigmas"]),
                      None if initial is None else _pose(initial))


def _node(value: Any, node_count: int) -> int:
    if not isinstance(value, int) or not 0 <= value < node_count:
        raise SnapshotError(f"node {value!r} is not one of 0..{node_count - 1}")
    return value


def _pose(values: Sequence[float]) -> tuple[float, float, float]:
    pose = _floats(values, (3,))
    return (float(pose[0]), float(pose[1]), float(pose[2]))


def _floats(values: Any, shape: tuple[int, ...]) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.shape != shape or not np.all(np.isfinite(array)):
        raise SnapshotError(f"expected {shape} finite numbers, got shape {array.shape}")
    return array


def _strings(values: Any) -> list[str]:
    if not isinstance(values, list) or not all(isinstance(v, str) for v in values):
        raise SnapshotError("expected a list of strings")
    return values


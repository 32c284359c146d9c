"""Reader and writer of map snapshots: UTF-8 JSON, ``format`` and ``version`` fields first.

A snapshot is the whole filter state (labels, settings, the generator's state, the
normal draws, the frames as ``mapping.frame_json`` records, the anchored language
evidence, the prior cache, and per particle its weight, regions, closures and update
list), so that restoring it and feeding the later observations gives exactly the state a
full replay gives. Version 1 snapshots read too. Anything malformed raises
``SnapshotError`` naming the field. What is stored and why: docs/design.md §6.13.
"""

from __future__ import annotations

import base64
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from mapping.errors import MappingError
from mapping.filter import FilterSettings
from mapping.frame import Frame
from mapping.frame_json import frame_from_record, frame_to_record
from mapping.label_prior import ObjectKey
from mapping.language_anchoring import AnchoredEvidence
from mapping.particle import MapState, Particle, PoseUpdate, Region
from mapping.solver import PoseSolver
from ontology.errors import InputError

FORMAT = "credalmap.topological-map"
VERSION = 2
READABLE_VERSIONS = (1, 2)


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
    prior: dict[ObjectKey, tuple[np.ndarray, np.ndarray]]
    particles: list[Particle]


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
        "prior": [{"objects": [_key_entry_json(entry) for entry in key],
                   "bounds": bounds.tolist(),
                   "alpha": alpha.tolist()} for key, (bounds, alpha) in state.prior.items()],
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


def _key_entry_json(entry: tuple) -> list[Any]:
    if len(entry) == 2:
        return list(entry)
    name, count, likelihoods = entry
    return [name, count, [None if item is None else list(item) for item in likelihoods]]


def _region_json(region: Region) -> dict[str, Any]:
    document = {"id": region.id, "nodes": region.nodes, "objects": region.objects,
                "alpha": region.alpha.tolist(),
                "language": None if region.language is None else region.language.tolist()}
    if region.likelihoods:
        document["likelihoods"] = {name: [None if item is None else list(item)
                                          for item in instances]
                                   for name, instances in region.likelihoods.items()}
    return document


def _particle_json(particle: Particle) -> dict[str, Any]:
    return {
        "log_weight": particle.log_weight,
        "next_region_id": particle.next_region_id,
        "node_region": particle.node_region,
        "loop_closures": [list(edge) for edge in particle.loop_closures],
        "regions": [_region_json(r) for r in particle.regions.values()],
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
                            f"(this build reads versions {READABLE_VERSIONS})")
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
            key = tuple(_key_entry(entry) for entry in item["objects"])
            prior[key] = (_floats(item["bounds"], (len(labels), 2)),
                          _floats(item["alpha"], (len(labels),)))
        particles: list[Particle] = []
        states: dict[tuple[PoseUpdate, ...], tuple[dict[str, Any], MapState]] = {}
        for i, item in enumerate(document["particles"]):
            field = f"particles[{i}]"
            particles.append(_particle(item, len(frames), len(labels), states))
    except (KeyError, TypeError, ValueError, IndexError, AttributeError, RuntimeError) as error:
        # RuntimeError: gtsam refusing the updates (a factor on a node never initialised)
        raise SnapshotError(f"snapshot field {field}: {type(error).__name__}: {error}") from error
    if len(particles) != settings.particles:
        raise SnapshotError(f"snapshot field particles: {len(particles)} particles, "
                            f"settings say {settings.particles}")
    return FilterState(labels, settings, rng_state, normals, frames, tuple(language), prior,
                       particles)


def _settings(item: dict[str, Any]) -> FilterSettings:
    names = {f.name for f in fields(FilterSettings)}
    if set(item) != names:
        raise SnapshotError(f"fields must be {sorted(names)}, got {sorted(item)}")
    values: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in item.items()}
    return FilterSettings(**values)


def _frame(item: dict[str, Any], index: int) -> Frame:
    if item["index"] != index:
        raise SnapshotError(f"index {item['index']} out of order")
    image = item.get("image")
    if isinstance(image, dict):  # bytes as base64; a path as {"path": ...} reads too
        image = base64.b64decode(image["base64"], validate=True) if "base64" in image \
            else str(image["path"])
    return frame_from_record({**item, "image": None}, image=image)


def _key_entry(entry: list[Any]) -> tuple:
    """``[name, count]`` or ``[name, count, likelihoods]`` (one per instance)."""
    if len(entry) == 2:
        return (str(entry[0]), int(entry[1]))
    name, count, likelihoods = entry
    instances = _likelihoods(likelihoods)
    if len(instances) != int(count):
        raise SnapshotError(f"{name!r}: {len(instances)} likelihoods for a count of {count}")
    return (str(name), int(count), instances)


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
    item: dict[str, Any], node_count: int, label_count: int,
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
    state = _state(item, updates, node_count, label_count)
    states.setdefault(updates, (stored, state))
    return Particle(state, log_weight)


def _state(item: dict[str, Any], updates: tuple[PoseUpdate, ...], node_count: int,
           label_count: int) -> MapState:
    node_region = [int(r) for r in item["node_region"]]
    regions = {}
    for r in item["regions"]:
        language = r["language"]
        region = Region(int(r["id"]), [_node(n, node_count) for n in r["nodes"]],
                        {str(k): int(v) for k, v in r["objects"].items()},
                        _floats(r["alpha"], (label_count,)),
                        None if language is None else _floats(language, (label_count,)),
                        {str(k): _likelihoods(v) for k, v in r.get("likelihoods", {}).items()})
        if any(len(v) != region.objects.get(k) for k, v in region.likelihoods.items()):
            raise SnapshotError(f"region {region.id}: likelihoods {region.likelihoods} do not "
                                f"match its objects {region.objects}")
        regions[region.id] = region
    if len(node_region) != node_count or any(r not in regions for r in node_region):
        raise SnapshotError("node_region must give a stored region for every frame")
    loop_closures = [(_node(a, node_count), _node(b, node_count))
                     for a, b in item["loop_closures"]]
    return MapState(PoseSolver.replayed(updates), node_region, regions, loop_closures,
                    int(item["next_region_id"]))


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


"""Applicability of spatial relations to region positions: numbers in [0, 1].

``A(f)`` (robot as landmark), ``A(f, l)`` (a region as landmark) or ``A(f, l1, l2)``
("between") says how well "f is REL l" fits the map: near, next to, far and around the
corner by distance, directions by an unnormalised von Mises on the bearing times a
range term, "down the hall", "at the end of the hall" and "n doors down" along the
robot's heading (a hall runs the way the robot faces along it), "across from" as the
landmark mirrored across the robot's line. Descriptions use it as a likelihood, answers
as the chance a person says yes. The formulas and the reference frames:
docs/design.md §7.4.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mapping.language.sentences import Relation
from mapping.language.view import Pose
from ontology.errors import InternalError

_ROBOT_OFFSETS = {Relation.FRONT: 0.0, Relation.BEHIND: np.pi,
                  Relation.LEFT: np.pi / 2, Relation.RIGHT: -np.pi / 2}
_LANDMARK_OFFSETS = {Relation.FRONT: np.pi, Relation.BEHIND: 0.0,
                     Relation.LEFT: np.pi / 2, Relation.RIGHT: -np.pi / 2}
_AT_POINT = 1e-9

ROBOT_ONLY = frozenset({Relation.END})
"""Relations understood relative to the robot only ("at the end of the hall")."""
LANDMARK_ONLY = frozenset({Relation.IN, Relation.BETWEEN})
"""Relations that need a landmark ("in the east wing", "between A and B")."""


@dataclass(frozen=True)
class RelationParameters:
    """Scales of the relation models, metres and von Mises concentrations."""

    near_sigma: float = 3.0
    far_sigma: float = 6.0
    kappa: float = 2.0
    range_sigma: float = 10.0
    down_kappa: float = 4.0
    down_sigma: float = 3.0
    next_distance: float = 4.0
    next_sigma: float = 2.0
    end_sigma: float = 8.0
    across_sigma: float = 3.0
    lateral_sigma: float = 6.0
    door_spacing: float = 4.0
    door_sigma: float = 2.0
    corner_distance: float = 8.0
    corner_sigma: float = 4.0
    past_sigma: float = 8.0
    in_sigma: float = 5.0


def robot_relative(
    relation: Relation, pose: Pose, positions: np.ndarray, params: RelationParameters,
    count: int | None = None,
) -> np.ndarray:
    """A(f) for every region position f (n, 2), the robot at ``pose`` being the landmark."""
    if relation in LANDMARK_ONLY:
        raise InternalError(f"{relation.value!r} needs a landmark")
    offsets = positions - np.asarray(pose[:2], dtype=float)
    heading = float(pose[2])
    distance = np.hypot(offsets[:, 0], offsets[:, 1])
    if relation in (Relation.DOWN, Relation.PAST):
        return (_direction(offsets, heading, params.down_kappa)
                * (1.0 - _gaussian(distance, params.down_sigma)))
    if relation is Relation.END:
        return (_direction(offsets, heading, params.down_kappa)
                * (1.0 - _gaussian(distance, params.end_sigma)))
    if relation is Relation.ACROSS:
        side = np.abs(np.sin(np.arctan2(offsets[:, 1], offsets[:, 0]) - heading))
        return (np.where(distance > _AT_POINT, np.exp(params.kappa * (side - 1.0)), 0.0)
                * _gaussian(distance, params.lateral_sigma))
    if relation is Relation.DOORS:
        along, lateral = _along_and_lateral(offsets, heading)
        return np.where(along > 0.0, _doors(along, count, params), 0.0) * _gaussian(
            lateral, params.lateral_sigma)
    if relation in _ROBOT_OFFSETS:
        return _directional(offsets, np.full(len(offsets), heading + _ROBOT_OFFSETS[relation]),
                            params)
    return _by_distance(relation, distance, params)


def landmark_relative(
    relation: Relation, pose: Pose, positions: np.ndarray, params: RelationParameters,
    count: int | None = None,
) -> np.ndarray:
    """A[f, l] for every pair of region positions, region l being the landmark."""
    if relation in ROBOT_ONLY or relation is Relation.BETWEEN:
        raise InternalError(f"{relation.value!r} is not relative to one landmark")
    n = len(positions)
    offsets = (positions[:, None, :] - positions[None, :, :]).reshape(-1, 2)
    distance = np.hypot(offsets[:, 0], offsets[:, 1])
    heading = float(pose[2])
    if relation in _LANDMARK_OFFSETS:
        to_landmark = positions - np.asarray(pose[:2], dtype=float)
        viewing = np.where(np.hypot(to_landmark[:, 0], to_landmark[:, 1]) > _AT_POINT,
                           np.arctan2(to_landmark[:, 1], to_landmark[:, 0]), heading)
        reference = np.broadcast_to(viewing + _LANDMARK_OFFSETS[relation], (n, n))
        values = _directional(offsets, reference.reshape(-1), params)
    elif relation in (Relation.DOWN, Relation.PAST):
        values = (_direction(offsets, heading, params.kappa)
                  * _gaussian(distance, params.past_sigma))
    elif relation is Relation.ACROSS:
        mirrored = _mirrored(positions, pose)
        gap = positions[:, None, :] - mirrored[None, :, :]
        values = _gaussian(np.hypot(gap[..., 0], gap[..., 1]), params.across_sigma).reshape(-1)
    elif relation is Relation.DOORS:
        along, lateral = _along_and_lateral(offsets, heading)
        values = _doors(np.abs(along), count, params) * _gaussian(lateral, params.lateral_sigma)
    elif relation is Relation.IN:
        values = _gaussian(distance, params.in_sigma)
    else:
        values = _by_distance(relation, distance, params)
    matrix = values.reshape(n, n).copy()
    np.fill_diagonal(matrix, 0.0)
    return matrix


def between(positions: np.ndarray, params: RelationParameters) -> np.ndarray:
    """A[f, l1, l2]: f near the midpoint of l1 and l2, within half their distance (at
    least ``in_sigma``); no region is between itself and another."""
    middle = (positions[:, None, :] + positions[None, :, :]) / 2.0
    gap = positions[:, None, None, :] - middle[None, :, :, :]
    spread = np.hypot(*(positions[:, None, :] - positions[None, :, :]).transpose(2, 0, 1))
    sigma = np.maximum(spread / 2.0, params.in_sigma)
    values = np.exp(-(gap[..., 0] ** 2 + gap[..., 1] ** 2) / (2.0 * sigma[None] ** 2))
    n = len(positions)
    index = np.arange(n)
    values[index, index, :] = 0.0
    values[index, :, index] = 0.0
    values[:, index, index] = 0.0
    return values


def _by_distance(relation: Relation, distance: np.ndarray, params: RelationParameters
                 ) -> np.ndarray:
    if relation is Relation.NEAR:
        return _gaussian(distance, params.near_sigma)
    if relation is Relation.NEXT:
        beyond = np.maximum(distance - params.next_distance, 0.0)
        return np.where(distance > _AT_POINT, _gaussian(beyond, params.next_sigma), 0.0)
    if relation is Relation.FAR:
        return 1.0 - _gaussian(distance, params.far_sigma)
    if relation is Relation.CORNER:
        return _gaussian(distance - params.corner_distance, params.corner_sigma)
    raise InternalError(f"relation {relation.value!r} has no spatial model")


def _doors(along: np.ndarray, count: int | None, params: RelationParameters) -> np.ndarray:
    """How well a distance along the hall fits ``count`` doors (one door: the next)."""
    expected = (count or 1) * params.door_spacing
    sigma = max(params.door_sigma, 0.25 * expected)
    return _gaussian(along - expected, sigma)


def _along_and_lateral(offsets: np.ndarray, heading: float) -> tuple[np.ndarray, np.ndarray]:
    """Components of ``offsets`` along the robot's heading and across it."""
    c, s = np.cos(heading), np.sin(heading)
    return offsets[:, 0] * c + offsets[:, 1] * s, -offsets[:, 0] * s + offsets[:, 1] * c


def _mirrored(positions: np.ndarray, pose: Pose) -> np.ndarray:
    """``positions`` mirrored across the line through the robot along its heading: the
    other side of the hall it walks."""
    normal = np.array([-np.sin(pose[2]), np.cos(pose[2])])
    side = (positions - np.asarray(pose[:2], dtype=float)) @ normal
    return positions - 2.0 * side[:, None] * normal[None, :]


def _directional(offsets: np.ndarray, reference: np.ndarray, params: RelationParameters
                 ) -> np.ndarray:
    distance = np.hypot(offsets[:, 0], offsets[:, 1])
    return _direction(offsets, reference, params.kappa) * _gaussian(distance,
                                                                     params.range_sigma)


def _gaussian(distance: np.ndarray, sigma: float) -> np.ndarray:
    return np.exp(-(distance**2) / (2.0 * sigma**2))


def _direction(offsets: np.ndarray, reference: np.ndarray | float, kappa: float) -> np.ndarray:
    """exp(κ (cos(β - φ) - 1)), 0 for a figure at the reference point."""
    distance = np.hypot(offsets[:, 0], offsets[:, 1])
    bearing = np.arctan2(offsets[:, 1], offsets[:, 0])
    values = np.exp(kappa * (np.cos(bearing - reference) - 1.0))
    return np.where(distance > _AT_POINT, values, 0.0)

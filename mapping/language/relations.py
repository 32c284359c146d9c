"""Applicability of spatial relations to region positions: numbers in [0, 1].

``A(f)`` (robot as landmark) or ``A(f, l)`` (a region as landmark) says how well "f is
REL l" fits the map: near and far by distance, directions by an unnormalised von Mises on
the bearing times a range term, "down the hall" along the robot's heading. Descriptions
use it as a likelihood, answers as the chance a person says yes. The formulas and the
reference frames: docs/design.md §7.4.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mapping.language.sentences import Relation
from mapping.language.view import Pose
from ontology.errors import InternalError

_ROBOT_OFFSETS = {Relation.FRONT: 0.0, Relation.BEHIND: np.pi,
                  Relation.LEFT: np.pi / 2, Relation.RIGHT: -np.pi / 2,
                  Relation.DOWN: 0.0}
_LANDMARK_OFFSETS = {Relation.FRONT: np.pi, Relation.BEHIND: 0.0,
                     Relation.LEFT: np.pi / 2, Relation.RIGHT: -np.pi / 2}
_AT_POINT = 1e-9


@dataclass(frozen=True)
class RelationParameters:
    """Scales of the relation models, metres and von Mises concentrations."""

    near_sigma: float = 3.0
    far_sigma: float = 6.0
    kappa: float = 2.0
    range_sigma: float = 10.0
    down_kappa: float = 4.0
    down_sigma: float = 3.0


def robot_relative(
    relation: Relation, pose: Pose, positions: np.ndarray, params: RelationParameters
) -> np.ndarray:
    """A(f) for every region position f (n, 2), the robot at ``pose`` being the landmark."""
    offsets = positions - np.asarray(pose[:2], dtype=float)
    heading = float(pose[2])
    if relation is Relation.DOWN:
        distance = np.hypot(offsets[:, 0], offsets[:, 1])
        return (_direction(offsets, heading, params.down_kappa)
                * (1.0 - _gaussian(distance, params.down_sigma)))
    return _applicability(relation, offsets, np.full(len(offsets), heading)
                          + _ROBOT_OFFSETS.get(relation, 0.0), params)


def landmark_relative(
    relation: Relation, pose: Pose, positions: np.ndarray, params: RelationParameters
) -> np.ndarray:
    """A[f, l] for every pair of region positions, region l being the landmark."""
    if relation is Relation.DOWN:
        raise InternalError("'down the hall' is relative to the robot only")
    offsets = positions[:, None, :] - positions[None, :, :]
    to_landmark = positions - np.asarray(pose[:2], dtype=float)
    viewing = np.where(np.hypot(to_landmark[:, 0], to_landmark[:, 1]) > _AT_POINT,
                       np.arctan2(to_landmark[:, 1], to_landmark[:, 0]), float(pose[2]))
    reference = np.broadcast_to(viewing + _LANDMARK_OFFSETS.get(relation, 0.0),
                                offsets.shape[:2])
    values = _applicability(relation, offsets.reshape(-1, 2), reference.reshape(-1), params)
    matrix = values.reshape(offsets.shape[:2])
    np.fill_diagonal(matrix, 0.0)
    return matrix


def _applicability(
    relation: Relation, offsets: np.ndarray, reference: np.ndarray, params: RelationParameters
) -> np.ndarray:
    distance = np.hypot(offsets[:, 0], offsets[:, 1])
    if relation is Relation.NEAR:
        return _gaussian(distance, params.near_sigma)
    if relation is Relation.FAR:
        return 1.0 - _gaussian(distance, params.far_sigma)
    if relation in _LANDMARK_OFFSETS:
        return _direction(offsets, reference, params.kappa) * _gaussian(distance,
                                                                        params.range_sigma)
    raise InternalError(f"relation {relation.value!r} has no spatial model")


def _gaussian(distance: np.ndarray, sigma: float) -> np.ndarray:
    return np.exp(-(distance**2) / (2.0 * sigma**2))


def _direction(offsets: np.ndarray, reference: np.ndarray | float, kappa: float) -> np.ndarray:
    """exp(κ (cos(β - φ) - 1)), 0 for a figure at the reference point."""
    distance = np.hypot(offsets[:, 0], offsets[:, 1])
    bearing = np.arctan2(offsets[:, 1], offsets[:, 0])
    values = np.exp(kappa * (np.cos(bearing - reference) - 1.0))
    return np.where(distance > _AT_POINT, values, 0.0)

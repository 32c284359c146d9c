"""Metric maps: the pose graph of each area optimised on its own, and of the whole tour.

A ``PoseGraphProblem`` is plain data, shipped to a worker; ``optimise`` builds the gtsam
graph there (a prior on the first node, odometry factors, the accepted loop closures)
and runs Levenberg-Marquardt from dead reckoning. Why areas alone, and the warm-up:
docs/design.md §8.8.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import gtsam
import numpy as np

from mapping.closure_validation import measurement_in_data
from mapping.filter import ANCHOR_SIGMAS, FilterSettings
from mapping.frame import Frame, Pose
from mapping.geometry import noise_from_sigmas, pose2
from mapping.odometry import odometry_sigmas


@dataclass(frozen=True)
class Closure:
    old: int
    new: int
    pose: Pose
    sigmas: Pose


@dataclass(frozen=True)
class PoseGraphProblem:
    name: str
    nodes: tuple[int, ...]
    odometry: tuple[Pose, ...]
    closures: tuple[Closure, ...]
    odometry_sigma_floor: Pose
    odometry_sigma_per_metre: Pose


@dataclass(frozen=True)
class PoseGraphSolution:
    name: str
    nodes: tuple[int, ...]
    poses: tuple[Pose, ...]
    factors: int
    iterations: int
    initial_error: float
    final_error: float
    seconds: float


def problem_for(
    name: str, frames: Sequence[Frame], nodes: Sequence[int],
    loop_closures: Sequence[tuple[int, int]], settings: FilterSettings,
) -> PoseGraphProblem:
    """The pose graph over ``nodes`` (map node indices, increasing) with the loop
    closures whose two ends are both among them."""
    members = set(nodes)
    closures = []
    for old, new in loop_closures:
        if old in members and new in members:
            measurement = measurement_in_data(frames[new], frames[old])
            if measurement is not None:
                closures.append(Closure(old, new, measurement.pose, measurement.sigmas))
    return PoseGraphProblem(
        name, tuple(nodes), tuple(frames[n].odometry for n in nodes), tuple(closures),
        settings.odometry_sigma_floor, settings.odometry_sigma_per_metre,
    )


def optimise(problem: PoseGraphProblem) -> PoseGraphSolution:
    """Levenberg-Marquardt on the problem's graph; ``seconds`` times the optimisation."""
    graph, initial = gtsam.NonlinearFactorGraph(), gtsam.Values()
    readings = [pose2(p) for p in problem.odometry]
    first = problem.nodes[0]
    graph.add(gtsam.PriorFactorPose2(first, readings[0], noise_from_sigmas(ANCHOR_SIGMAS)))
    initial.insert(first, readings[0])
    for k in range(1, len(problem.nodes)):
        motion = readings[k - 1].between(readings[k])
        length = float(np.hypot(motion.x(), motion.y()))
        sigmas = odometry_sigmas(problem.odometry_sigma_floor, problem.odometry_sigma_per_metre,
                                 length)
        graph.add(gtsam.BetweenFactorPose2(problem.nodes[k - 1], problem.nodes[k], motion,
                                           noise_from_sigmas(sigmas)))
        initial.insert(problem.nodes[k], initial.atPose2(problem.nodes[k - 1]).compose(motion))
    for closure in problem.closures:
        graph.add(gtsam.BetweenFactorPose2(closure.old, closure.new, pose2(closure.pose),
                                           noise_from_sigmas(closure.sigmas)))
    _warm_up()
    start = time.perf_counter()
    optimizer = gtsam.LevenbergMarquardtOptimizer(graph, initial)
    result = optimizer.optimize()
    seconds = time.perf_counter() - start
    poses = tuple((float(p.x()), float(p.y()), float(p.theta()))
                  for p in (result.atPose2(n) for n in problem.nodes))
    return PoseGraphSolution(
        problem.name, problem.nodes, poses, int(graph.size()), int(optimizer.iterations()),
        float(graph.error(initial)), float(graph.error(result)), seconds,
    )


@cache
def _warm_up() -> None:
    graph, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
    noise = noise_from_sigmas(ANCHOR_SIGMAS)
    graph.add(gtsam.PriorFactorPose2(0, gtsam.Pose2(), noise))
    graph.add(gtsam.BetweenFactorPose2(0, 1, gtsam.Pose2(1.0, 0.0, 0.0), noise))
    values.insert(0, gtsam.Pose2())
    values.insert(1, gtsam.Pose2(0.9, 0.1, 0.0))
    gtsam.LevenbergMarquardtOptimizer(graph, values).optimize()

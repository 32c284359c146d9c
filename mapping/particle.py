"""One hypothesis of the map's topology: its graph and the Gaussian over its poses.

A hypothesis is a ``MapState``: the graph (nodes = places along the trajectory; edges =
odometry between consecutive nodes and accepted loop closures) and its pose solver
(``mapping.solver``: the Gaussian over the ``Pose2`` of its nodes, the Rao-Blackwellized
part, since given the topology the poses are Gaussian, with the iSAM2 that relinearises
it). A ``Particle`` is a state with a log weight. The regions are the map's, shared by
every particle (``mapping.regions``).

Particles share states. Everything in a state follows from the ordered list of updates
it received (the solver is deterministic), so particles that made the same updates
(copies made by resampling, until their loop closures differ) are in one state,
computed once, copy-on-write:

* the filter advances each distinct state once per step (``extend``: the odometry
  factor, in place, for all its particles at once);
* a particle that takes a loop closure moves to the child state ``after(update)``;
  particles of one state taking the same closure reach the same child;
* a child is lazy: its solver is made from the parent's only when something reads
  it, so the many children that resampling drops cost nothing; solvers are immutable,
  so a child made later sees the parent's solver as it was.

What is computed from a state alone (the proposal, gated densities) is cached on it
(``derived``) until it changes.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass, field, replace
from typing import Any

import gtsam
import numpy as np

from mapping.gaussian import PoseGaussian, read_only
from mapping.solver import PoseSolver
from mapping.update import PoseUpdate

__all__ = ["MapState", "Particle", "PoseUpdate", "distinct_states"]


class MapState:
    """A topology hypothesis: graph, pose solver and values derived from them, shared by
    the particles that made the same updates (see the module docstring).

    A state holds its children only weakly, and a child its parent strongly until the
    child is extended (the next step): within a step every particle finds the states
    the others reached, and afterwards no reference cycle keeps a dead state alive.
    """

    def __init__(
        self,
        solver: PoseSolver | None = None,
        loop_closures: list[tuple[int, int]] | None = None,
    ) -> None:
        self._solver: PoseSolver | None = PoseSolver.empty() if solver is None else solver
        self._source: tuple[PoseSolver, PoseUpdate] | None = None
        """For a lazy state: the solver and the update its own solver is made of."""
        self.loop_closures: list[tuple[int, int]] = loop_closures or []
        self.node_count = self._solver.gaussian.node_count
        self._derived: dict[Hashable, Any] = {}
        """Values computed from the solver and the graph (``derived``)."""
        self._children: weakref.WeakValueDictionary[PoseUpdate, MapState] = (
            weakref.WeakValueDictionary())
        self._parent: MapState | None = None
        """The state ``after`` made this one from, until this one is extended."""
        self._places: np.ndarray = np.zeros(0, dtype=int)
        self._places_closures = 0
        """How many of ``loop_closures`` ``_places`` reflects (``places``)."""
        self._topology: tuple[np.ndarray | None, tuple[int, ...]] = (None, ())
        """``places`` and its tuple, as ``topology`` last made it."""

    # -- the solver --------------------------------------------------------------------
    @property
    def solver(self) -> PoseSolver:
        """The state's pose solver, made now if the state is lazy."""
        if self._solver is None:
            assert self._source is not None, "a lazy state keeps what it is made of"
            solver, update = self._source
            self._solver, self._source = solver.after(update), None
        return self._solver

    @property
    def is_lazy(self) -> bool:
        """Whether the solver is still to be made (nothing has read the state yet)."""
        return self._solver is None

    @property
    def gaussian(self) -> PoseGaussian:
        return self.solver.gaussian

    @property
    def isam(self) -> gtsam.ISAM2:
        """The iSAM2 of the last sync (``mapping.solver``): read it, never update it."""
        return self.solver.isam

    @property
    def pose_updates(self) -> tuple[PoseUpdate, ...]:
        if self._source is not None:
            return (*self._source[0].updates, self._source[1])
        return self.solver.updates

    def extend(self, update: PoseUpdate) -> None:
        """Give the update to this state in place: for every particle in the state at
        once (the filter's odometry step)."""
        self._solver = self.solver.after(update)
        self.node_count += update.new_node is not None
        self._children.clear()
        self._parent = None
        self._derived.clear()

    def after(self, update: PoseUpdate) -> MapState:
        """The state one more update leads to, the same object for every particle of
        this state; new ones are lazy. A loop closure is recorded in ``loop_closures``."""
        child = self._children.get(update)
        if child is None:
            child = MapState(self.solver, list(self.loop_closures))
            child._solver, child._source = None, (self.solver, update)
            child._parent = self
            child.node_count = self.node_count + (update.new_node is not None)
            if update.new_node is None:
                assert update.second is not None
                child.loop_closures.append((update.first, update.second))
                places = self.places()
                if max(update.first, update.second) < len(places):
                    child._places = read_only(_joined(places, update.first, update.second))
                    child._places_closures = len(child.loop_closures)
            self._children[update] = child
        return child

    def deep_copy(self) -> MapState:
        """An independent state: its own iSAM2 (``ISAM2(other)``)."""
        solver = self.solver
        return MapState(replace(solver, isam=gtsam.ISAM2(solver.isam)),
                        list(self.loop_closures))

    # -- derived values ----------------------------------------------------------------
    def derived(self, key: Hashable, compute: Callable[[], Any]) -> Any:
        """``compute()`` once per state and ``key`` until the state changes in place
        (``extend``): for values that depend on nothing but the state and ``key``."""
        if key not in self._derived:
            self._derived[key] = compute()
        return self._derived[key]

    def marginal_covariances(self, count: int) -> np.ndarray:
        """(count, 3, 3) marginal covariances of nodes 0..count-1."""
        return self.gaussian.marginals[:count]

    # -- graph ---------------------------------------------------------------------------
    def pose(self, node: int) -> gtsam.Pose2:
        return self.gaussian.pose(node)

    def poses(self) -> np.ndarray:
        """Estimated (x, y, theta) of every node, one row per node."""
        return self.gaussian.poses()

    def topology(self) -> tuple[int, ...]:
        """The partition of nodes into distinct places that the loop closures induce.

        Canonical, so particles compare by value: entry ``i`` is the smallest node index
        of the place node ``i`` belongs to. Kept per state, made again whenever
        ``places`` is: particles share states, and every read of the most probable map
        asks each particle for its topology (at 1,000 nodes a tuple of 1,000).
        """
        places = self.places()
        if self._topology[0] is not places:
            self._topology = (places, tuple(places.tolist()))
        return self._topology[1]

    def places(self) -> np.ndarray:
        """``topology`` as an array (read-only), kept up to date as it grows: a new node
        is a place of its own, a closure made by ``after`` joins two places; computed
        afresh only when the closures changed otherwise."""
        if self._places_closures != len(self.loop_closures):
            self._places = read_only(_partition(self.node_count, self.loop_closures))
            self._places_closures = len(self.loop_closures)
        elif len(self._places) < self.node_count:
            self._places = read_only(np.concatenate(
                [self._places, np.arange(len(self._places), self.node_count)]))
        return self._places


@dataclass
class Particle:
    """A map state with a log weight. The state may be shared with other particles:
    read it freely; change it only through ``apply`` (which moves the particle to the
    child state) or, for a state of its own (a fresh ``Particle()`` or a ``copy``),
    directly."""

    state: MapState = field(default_factory=MapState)
    log_weight: float = 0.0

    def copy(self) -> Particle:
        """An independent particle: its own iSAM2."""
        return Particle(self.state.deep_copy(), self.log_weight)

    def apply(self, update: PoseUpdate) -> None:
        """Make the update: move on to the state it leads to (shared, see MapState)."""
        self.state = self.state.after(update)

    # -- the state's contents, for reading (and changing a state of its own) ------------
    @property
    def loop_closures(self) -> list[tuple[int, int]]:
        return self.state.loop_closures

    @property
    def pose_updates(self) -> tuple[PoseUpdate, ...]:
        return self.state.pose_updates

    @property
    def node_count(self) -> int:
        return self.state.node_count

    def marginal_covariances(self, count: int) -> np.ndarray:
        return self.state.marginal_covariances(count)

    def pose(self, node: int) -> gtsam.Pose2:
        return self.state.pose(node)

    def poses(self) -> np.ndarray:
        return self.state.poses()

    def topology(self) -> tuple[int, ...]:
        return self.state.topology()


def _partition(node_count: int, loop_closures: Iterable[tuple[int, int]]) -> np.ndarray:
    """Entry i: the smallest node of the place of node i, from scratch (union-find)."""
    parent = list(range(node_count))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for a, b in loop_closures:
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    return np.array([root(i) for i in range(node_count)], dtype=int)


def _joined(places: np.ndarray, a: int, b: int) -> np.ndarray:
    """``places`` with the places of nodes a and b made one."""
    low, high = sorted((int(places[a]), int(places[b])))
    return np.where(places == high, low, places)


def distinct_states(particles: Iterable[Particle]) -> list[MapState]:
    """The particles' states, each once, in order of first appearance."""
    return list({id(p.state): p.state for p in particles}.values())

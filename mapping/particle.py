"""One hypothesis of the map: a topology, the Gaussian over its poses, its region labels.

A hypothesis is a ``MapState``: the graph (nodes = places along the trajectory, each in
a region; edges = odometry between consecutive nodes and accepted loop closures), its
pose solver (``mapping.solver``: the Gaussian over the ``Pose2`` of its nodes, the
Rao-Blackwellized part, since given the topology the poses are Gaussian, with the
iSAM2 that relinearises it) and a Dirichlet over labels per region. A ``Particle`` is a
state with a log weight.

Particles share states. Everything in a state follows from the ordered list of updates
it received (the solver is deterministic; regions follow from the frames and the
closures), so particles that made the same updates (copies made by resampling, until
their loop closures differ) are in one state, computed once, copy-on-write:

* the filter advances each distinct state once per step (``extend``: the odometry
  factor, in place, for all its particles at once);
* a particle that takes a loop closure moves to the child state ``after(update)``;
  particles of one state taking the same closure reach the same child;
* a child is lazy: its solver is made from the parent's only when something reads
  it, so the many children that resampling drops cost nothing; solvers are immutable,
  so a child made later sees the parent's solver as it was;
* regions are copy-on-write too: a child starts with the parent's ``Region`` objects
  and copies one only to change it (``writable_region``).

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
from mapping.label_prior import Sightings
from mapping.solver import PoseSolver
from mapping.update import PoseUpdate

__all__ = ["MapState", "Particle", "PoseUpdate", "Region", "distinct_states"]


@dataclass
class Region:
    """A group of nodes believed to be one room or hallway.

    ``alpha`` is the credal part of the Dirichlet over labels: the IDM prior share s/K
    plus the pseudo-counts of the classification of the region's objects, all of its
    stops' objects classified as one place (``LabelPrior.evidence``; docs/design.md §5.5).

    ``objects`` holds, per concept, the largest count seen at any one node of the region:
    without object identities, the largest simultaneous count is the best guess of how
    many instances the region has (a sum would count one chair seen twice as two).

    ``likelihoods`` holds, for the concepts whose kept stop saw them with doubt, that
    stop's per-instance likelihood bounds (None for a sure instance); a concept absent
    from it was seen surely, so counts-only maps leave it empty (``sightings``).

    ``language`` holds the pseudo-counts language adds (``mapping.language_anchoring``);
    the region's Dirichlet is ``dirichlet = alpha + language``: the credal prior part,
    which grows with the stops, plus the language part, which is replaced whenever the
    language model sends its evidence again.
    """

    id: int
    nodes: list[int]
    objects: dict[str, int]
    alpha: np.ndarray
    language: np.ndarray | None = None
    likelihoods: Sightings = field(default_factory=dict)

    def copy(self) -> Region:
        return Region(self.id, list(self.nodes), dict(self.objects), self.alpha.copy(),
                      None if self.language is None else self.language.copy(),
                      dict(self.likelihoods))

    @property
    def sightings(self) -> Sightings:
        """The region's objects with their likelihoods, as the prior source is asked."""
        return {name: self.likelihoods.get(name, (None,) * count)
                for name, count in self.objects.items()}

    @property
    def dirichlet(self) -> np.ndarray:
        """The Dirichlet's parameters: credal prior part plus language part."""
        return self.alpha if self.language is None else self.alpha + self.language

    @property
    def label_distribution(self) -> np.ndarray:
        """The Dirichlet mean: P(label | region) for this particle."""
        dirichlet = self.dirichlet
        return dirichlet / dirichlet.sum()


class MapState:
    """A topology hypothesis: graph, pose solver, regions, and values derived from them,
    shared by the particles that made the same updates (see the module docstring).

    A state holds its children only weakly, and a child its parent strongly until the
    child is extended (the next step): within a step every particle finds the states
    the others reached, and afterwards no reference cycle keeps a dead state alive.
    """

    def __init__(
        self,
        solver: PoseSolver | None = None,
        node_region: list[int] | None = None,
        regions: dict[int, Region] | None = None,
        loop_closures: list[tuple[int, int]] | None = None,
        next_region_id: int = 0,
    ) -> None:
        self._solver: PoseSolver | None = PoseSolver.empty() if solver is None else solver
        self._source: tuple[PoseSolver, PoseUpdate] | None = None
        """For a lazy state: the solver and the update its own solver is made of."""
        self.node_region: list[int] = [] if node_region is None else node_region
        self.regions: dict[int, Region] = {} if regions is None else regions
        self.loop_closures: list[tuple[int, int]] = loop_closures or []
        self.next_region_id = next_region_id
        self._owned: set[int] = set(self.regions)
        """Ids of the regions no other state shares (``writable_region``)."""
        self._derived: dict[Hashable, Any] = {}
        """Values computed from the solver and the graph (``derived``)."""
        self._derived_from_regions: dict[Hashable, Any] = {}
        """Values computed from the regions too (``derived(..., reads_regions=True)``)."""
        self._children: weakref.WeakValueDictionary[PoseUpdate, MapState] = (
            weakref.WeakValueDictionary())
        self._parent: MapState | None = None
        """The state ``after`` made this one from, until this one is extended."""
        self._places: np.ndarray = np.zeros(0, dtype=int)
        self._places_closures = 0
        """How many of ``loop_closures`` ``_places`` reflects (``places``)."""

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
        self._children.clear()
        self._parent = None
        self._derived.clear()
        self._derived_from_regions.clear()

    def after(self, update: PoseUpdate,
              prepare: Callable[[MapState], object] | None = None) -> MapState:
        """The state one more update leads to, the same object for every particle of
        this state; new ones are lazy and get ``prepare(child)`` once (the filter merges
        regions there). A loop closure is recorded in ``loop_closures``."""
        child = self._children.get(update)
        if child is None:
            child = MapState(None, list(self.node_region), dict(self.regions),
                             list(self.loop_closures), self.next_region_id)
            child._solver, child._source = None, (self.solver, update)
            child._parent = self
            child._owned = set()
            self._owned = set()  # the regions are shared with the child now
            if update.new_node is None:
                assert update.second is not None
                child.loop_closures.append((update.first, update.second))
                places = self.places()
                if max(update.first, update.second) < len(places):
                    child._places = read_only(_joined(places, update.first, update.second))
                    child._places_closures = len(child.loop_closures)
            if prepare is not None:
                prepare(child)
            self._children[update] = child
        return child

    def deep_copy(self) -> MapState:
        """An independent state: its own iSAM2 (``ISAM2(other)``) and regions."""
        solver = self.solver
        return MapState(replace(solver, isam=gtsam.ISAM2(solver.isam)),
                        list(self.node_region),
                        {rid: region.copy() for rid, region in self.regions.items()},
                        list(self.loop_closures), self.next_region_id)

    # -- derived values ----------------------------------------------------------------
    def derived(self, key: Hashable, compute: Callable[[], Any],
                reads_regions: bool = False) -> Any:
        """``compute()`` once per state and ``key`` until the state changes in place
        (``extend``; or, with ``reads_regions``, a region changed): for values that depend
        on nothing but the state and ``key``."""
        cache = self._derived_from_regions if reads_regions else self._derived
        if key not in cache:
            cache[key] = compute()
        return cache[key]

    def marginal_covariances(self, count: int) -> np.ndarray:
        """(count, 3, 3) marginal covariances of nodes 0..count-1."""
        return self.gaussian.marginals[:count]

    # -- graph and regions -------------------------------------------------------------
    @property
    def node_count(self) -> int:
        return len(self.node_region)

    def pose(self, node: int) -> gtsam.Pose2:
        return self.gaussian.pose(node)

    def poses(self) -> np.ndarray:
        """Estimated (x, y, theta) of every node, one row per node."""
        return self.gaussian.poses()

    def region_of(self, node: int) -> Region:
        return self.regions[self.node_region[node]]

    def new_region(self, alpha: np.ndarray) -> Region:
        region = Region(self.next_region_id, [], {}, alpha)
        self.regions[region.id] = region
        self._owned.add(region.id)
        self.next_region_id += 1
        self._derived_from_regions.clear()
        return region

    def writable_region(self, region_id: int) -> Region:
        """The region, copied first if another state shares it: change regions only
        through this (or ``new_region``)."""
        if region_id not in self._owned:
            self.regions[region_id] = self.regions[region_id].copy()
            self._owned.add(region_id)
        self._derived_from_regions.clear()
        return self.regions[region_id]

    def topology(self) -> tuple[int, ...]:
        """The partition of nodes into distinct places that the loop closures induce.

        Canonical, so particles compare by value: entry ``i`` is the smallest node index
        of the place node ``i`` belongs to.
        """
        return tuple(self.places().tolist())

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
        """An independent particle: its own iSAM2 and regions."""
        return Particle(self.state.deep_copy(), self.log_weight)

    def apply(self, update: PoseUpdate) -> None:
        """Make the update: move on to the state it leads to (shared, see MapState)."""
        self.state = self.state.after(update)

    # -- the state's contents, for reading (and changing a state of its own) ------------
    @property
    def node_region(self) -> list[int]:
        return self.state.node_region

    @node_region.setter
    def node_region(self, value: list[int]) -> None:
        self.state.node_region = value

    @property
    def regions(self) -> dict[int, Region]:
        return self.state.regions

    @property
    def loop_closures(self) -> list[tuple[int, int]]:
        return self.state.loop_closures

    @property
    def next_region_id(self) -> int:
        return self.state.next_region_id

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

    def region_of(self, node: int) -> Region:
        return self.state.region_of(node)

    def new_region(self, alpha: np.ndarray) -> Region:
        return self.state.new_region(alpha)

    def writable_region(self, region_id: int) -> Region:
        return self.state.writable_region(region_id)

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

"""One hypothesis of the map: a topology, the Gaussian over its poses, its region labels.

A hypothesis is a ``MapState``: the graph (nodes = places along the trajectory, each in
a region; edges = odometry between consecutive nodes and accepted loop closures), its
``gtsam.ISAM2`` over ``Pose2`` keyed by node index (the Rao-Blackwellized part: given
the topology, poses are Gaussian) and a Dirichlet over labels per region. A
``Particle`` is a state with a log weight.

Particles share states. Everything in a state follows from the ordered list of updates
it received (iSAM2 is deterministic; regions follow from the frames and the closures),
so particles that made the same updates (copies made by resampling, until their loop
closures differ) are in one state, computed once, copy-on-write:

* the filter advances each distinct state once per step (``extend``: the odometry
  factor, in place, for all its particles at once);
* a particle that takes a loop closure moves to the child state ``after(update)``;
  particles of one state taking the same closure reach the same child;
* a child is lazy: its iSAM2 is the parent's with the pending updates, built
  (``ISAM2(other)`` plus ``update``) only when something reads it, so the many children
  that resampling drops cost no solver work; one whose parent no particle holds any
  more takes the parent's iSAM2 over instead of copying it (``materialise``);
* gating a particle's further proposals on the child of a loop closure it just
  accepted does not build the child either: ``linear_pose`` and
  ``covariance_columns`` solve the child's linear system from the parent's columns
  (``mapping.covariance.ClosureUpdate``), what iSAM2 computes unless it relinearises;
* regions are copy-on-write too: a child starts with the parent's ``Region`` objects
  and copies one only to change it (``writable_region``).

``rebuild_isam`` re-runs the update list into a fresh iSAM2 and gets exactly the same
solver state (what snapshots use; see ``run_update`` for why the estimate is refreshed
after every update).

Marginal covariances and what is computed from them are cached per state, exact up to
rounding (an iSAM2 changed behind the state's back would leave the cache stale): in the
linearised system a new node joined by one odometry factor leaves the marginals of the
older nodes unchanged (marginalising the new node out gives back the old factor graph),
so they are only recomputed after an update that adds a factor between existing nodes
(a loop closure) or relinearises any variable; otherwise a step computes one marginal,
the new node's, instead of one per node.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Hashable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import gtsam
import numpy as np

from mapping.covariance import ClosureUpdate, CovarianceColumns, all_marginals
from mapping.frame import Pose
from mapping.geometry import noise_from_sigmas, pose2
from mapping.labels import Sightings

COVARIANCE_COLUMNS = ("covariance columns",)
"""``MapState.derived`` key of the state's ``CovarianceColumns``."""
LOOP_CLOSURES_PER_NODE_FOR_TREE = 10
"""A state with at least one loop closure per this many nodes has its marginals computed
in one pass over a Bayes tree (``MapState.marginal_covariances``). Measured on simulated
tours: a 990-node chain with a few closures, iSAM2 node by node 16 ms, the pass 31 ms;
300 nodes with 381 closures, iSAM2 73 ms, the pass 31 ms. The threshold lies between;
either way the marginals are exact."""
MAX_COLUMN_UPDATES = 32
"""Columns carried through this many updates are factorised afresh: a column of updated
columns is computed through every update since the factorisation."""


@dataclass
class Region:
    """A group of nodes believed to be one room or hallway.

    ``alpha`` is the credal part of the Dirichlet over labels: the IDM prior share s/K
    plus, for every node, the pseudo-counts its objects' credal prior adds
    (``LabelPrior.evidence``). Each
    stop is one soft observation of the region's label, so one spurious chair among ten
    hallway stops is outvoted, where classifying the union of the region's objects would
    let it rule out Hallway (the ontology says hallways contain no interior objects).
    Revisits of one place count again: stops are treated as independent observations.

    ``objects`` holds, per concept, the largest count seen at any one node of the region:
    without object identities, the largest simultaneous count is the best guess of how
    many instances the region has (a sum would count one chair seen twice as two).

    ``likelihoods`` holds, for the concepts whose kept stop saw them with doubt, that
    stop's per-instance likelihood bounds (None for a sure instance); a concept absent
    from it was seen surely, so counts-only maps leave it empty (``sightings``).

    ``language`` holds the pseudo-counts language adds (``mapping.language_evidence``);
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


@dataclass(frozen=True)
class PoseUpdate:
    """One ``ISAM2.update`` of a particle: a single factor and at most one new node.

    ``second is None``: a prior ``measured`` on node ``first``. Otherwise a between factor
    saying node ``second`` is at ``measured`` in node ``first``'s frame. ``initial`` is
    the initial estimate of the factor's new node (``second``, or ``first`` for a prior);
    None when both nodes already exist (a loop closure).
    """

    first: int
    second: int | None
    measured: Pose
    sigmas: Pose
    initial: Pose | None = None

    @property
    def new_node(self) -> int | None:
        if self.initial is None:
            return None
        return self.first if self.second is None else self.second

    def factor_graph(self) -> tuple[gtsam.NonlinearFactorGraph, gtsam.Values]:
        graph, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
        noise = noise_from_sigmas(self.sigmas)
        if self.second is None:
            graph.add(gtsam.PriorFactorPose2(self.first, pose2(self.measured), noise))
        else:
            graph.add(gtsam.BetweenFactorPose2(self.first, self.second, pose2(self.measured),
                                               noise))
        if self.initial is not None:
            values.insert(self.new_node, pose2(self.initial))
        return graph, values


class MapState:
    """A topology hypothesis: graph, solver state, regions, and values derived from them,
    shared by the particles that made the same updates (see the module docstring).

    A state holds its children only weakly, and a child its parent strongly until the
    child is extended (the next step): within a step every particle finds the states
    the others reached, and afterwards no reference cycle keeps a dead state and its
    iSAM2 alive until the garbage collector happens to run. A lazy state also holds the
    state its iSAM2 is built from, until it is built.
    """

    def __init__(
        self,
        isam: gtsam.ISAM2 | None = None,
        node_region: list[int] | None = None,
        regions: dict[int, Region] | None = None,
        loop_closures: list[tuple[int, int]] | None = None,
        next_region_id: int = 0,
        pose_updates: list[PoseUpdate] | None = None,
        covariances: list[np.ndarray] | None = None,
    ) -> None:
        self._isam: gtsam.ISAM2 | None = gtsam.ISAM2() if isam is None else isam
        self.node_region: list[int] = [] if node_region is None else node_region
        self.regions: dict[int, Region] = {} if regions is None else regions
        self.loop_closures: list[tuple[int, int]] = loop_closures or []
        self.next_region_id = next_region_id
        self.pose_updates: list[PoseUpdate] = pose_updates or []
        self._covariances: list[np.ndarray] = covariances or []
        self._owned: set[int] = set(self.regions)
        """Ids of the regions no other state shares (``writable_region``)."""
        self._derived: dict[Hashable, Any] = {}
        """Values computed from the solver and the graph (``derived``)."""
        self._derived_from_regions: dict[Hashable, Any] = {}
        """Values computed from the regions too (``derived(..., reads_regions=True)``)."""
        self._children: weakref.WeakValueDictionary[PoseUpdate, MapState] = (
            weakref.WeakValueDictionary())
        self._base: MapState | None = None
        """For a lazy state: the built state its iSAM2 derives from."""
        self._parent: MapState | None = None
        """The state ``after`` made this one from, until this one is extended."""
        self._pending: list[PoseUpdate] = []
        """For a lazy state: the updates still to run on the base's iSAM2."""
        self._closure: ClosureUpdate | None = None
        """For a lazy state made by a loop closure: that closure in the linear system,
        once asked for (``_closure_update``)."""

    # -- the solver --------------------------------------------------------------------
    @property
    def isam(self) -> gtsam.ISAM2:
        """The state's iSAM2, built now if the state is lazy."""
        if self._isam is None:
            self.materialise()
        assert self._isam is not None
        return self._isam

    @property
    def covariances(self) -> list[np.ndarray]:
        """Marginal covariances of nodes 0, 1, ... valid in this state (built first)."""
        if self._isam is None:
            self.materialise()
        return self._covariances

    @property
    def is_lazy(self) -> bool:
        return self._isam is None

    @property
    def base(self) -> MapState | None:
        """The built state a lazy state's iSAM2 will derive from (None when built)."""
        return self._base

    def materialise(self, take_over: bool = False) -> None:
        """Build a lazy state's iSAM2: the base's, copied (or, with ``take_over``, taken:
        only when no particle will read the base again), plus the pending updates."""
        if self._isam is not None:
            return
        base = self._base
        assert base is not None and base._isam is not None, "a lazy state keeps its base"
        marginals = self._linear_marginals()
        if take_over:
            isam, base._isam = base._isam, None
            base._base, base._pending = None, []  # unusable from now on
        else:
            isam = gtsam.ISAM2(base._isam)
        keeps, relinearised = True, False
        for update in self._pending:
            result = run_update(isam, update)
            keeps = keeps and update.new_node is not None
            relinearised = relinearised or result.getVariablesRelinearized() > 0
        closure = self._closure
        self._isam, self._base, self._pending, self._closure = isam, None, [], None
        if marginals is not None and closure is not None and not relinearised:
            self._covariances = list(marginals)
            self._derived[COVARIANCE_COLUMNS] = closure.columns
        elif relinearised or not keeps:
            self._covariances = []

    def _closure_update(self) -> ClosureUpdate | None:
        """For a lazy state whose last pending update is a loop closure, made from a
        state whose covariance columns are at hand (a built one, or a lazy one with its
        own closure update): that closure in the linear system, made once. Else None."""
        parent = self._parent
        if self._closure is None and self.is_lazy and parent is not None \
                and self._pending[-1].new_node is None:
            columns = parent._linear_columns()
            if columns is not None and columns.depth < MAX_COLUMN_UPDATES:
                assert self._base is not None
                graph, _ = self._pending[-1].factor_graph()
                self._closure = ClosureUpdate(columns, graph.at(0),
                                              self._base.linearisation_point(), parent.delta)
        return self._closure

    def _linear_columns(self) -> CovarianceColumns | None:
        """The covariance columns if at hand: cached, or a lazy state's from its closure
        update (None when they would need a factorisation or building)."""
        if not self.is_lazy:
            return self._derived.get(COVARIANCE_COLUMNS)
        closure = self._closure_update()
        return None if closure is None else closure.columns

    def _linear_marginals(self) -> np.ndarray | None:
        """Every node's marginal in the state's linear system, without building or
        solving: a built state's cache if complete, a lazy state's from its parent's
        through its closure update; else None."""
        if not self.is_lazy:
            complete = len(self._covariances) == self.node_count
            return np.array(self._covariances) if complete else None
        closure = self._closure_update()
        if closure is None:
            return None
        assert self._parent is not None  # a closure update is made from the parent
        before = self._parent._linear_marginals()
        return None if before is None else closure.marginals(before)

    def extend(self, update: PoseUpdate) -> None:
        """Give the update to this state's iSAM2 in place: for every particle in the
        state at once (the filter's odometry step)."""
        columns = self._derived.get(COVARIANCE_COLUMNS)
        result = run_update(self.isam, update)
        self.pose_updates.append(update)
        exact = update.new_node is not None and result.getVariablesRelinearized() == 0
        if not exact:
            self._covariances = []
        self._children.clear()
        self._parent = None
        self._derived.clear()
        self._derived_from_regions.clear()
        if exact and update.second is not None and columns is not None \
                and columns.depth < MAX_COLUMN_UPDATES:
            graph, _ = update.factor_graph()
            self._derived[COVARIANCE_COLUMNS] = columns.after_new_node(
                graph.at(0), self.isam.getLinearizationPoint())

    def after(self, update: PoseUpdate,
              prepare: Callable[[MapState], None] | None = None) -> MapState:
        """The state one more update leads to, the same object for every particle of
        this state; new ones are lazy and get ``prepare(child)`` once (the filter merges
        regions there). A loop closure is recorded in ``loop_closures``."""
        child = self._children.get(update)
        if child is None:
            child = MapState(None, list(self.node_region), dict(self.regions),
                             list(self.loop_closures), self.next_region_id,
                             self.pose_updates + [update], list(self._covariances))
            child._owned = set()
            self._owned = set()  # the regions are shared with the child now
            child._isam = None
            child._parent = self
            child._base = self._base if self.is_lazy else self
            child._pending = self._pending + [update]
            if update.new_node is None:
                assert update.second is not None
                child.loop_closures.append((update.first, update.second))
            if prepare is not None:
                prepare(child)
            self._children[update] = child
        return child

    def deep_copy(self) -> MapState:
        """An independent state with its own iSAM2 (``ISAM2(other)``) and regions."""
        return MapState(gtsam.ISAM2(self.isam), list(self.node_region),
                        {rid: region.copy() for rid, region in self.regions.items()},
                        list(self.loop_closures), self.next_region_id,
                        list(self.pose_updates), list(self.covariances))

    # -- derived values ----------------------------------------------------------------
    def covariance_columns(self) -> CovarianceColumns:
        """Covariance columns of this state's poses (``mapping.covariance``), cached; a
        lazy state's from its closure update when it has one, without building it."""
        columns = self._linear_columns()
        if columns is not None:
            return columns
        return self.derived(COVARIANCE_COLUMNS,
                            lambda: CovarianceColumns.factorised(self.isam, self.node_count))

    def delta(self, node: int) -> np.ndarray:
        """iSAM2's δ of ``node`` (its estimate is the linearisation point retracted by
        δ; cached as a copy, as gtsam hands out a reference that later updates change); a
        lazy state's from its closure update when it has one, without building."""
        closure = self._closure_update()
        if closure is not None:
            return closure.delta(node)
        return self.derived(("delta",), lambda: gtsam.VectorValues(self.isam.getDelta())
                            ).at(node)

    def linearisation_point(self) -> gtsam.Values:
        """A copy of iSAM2's linearisation point (cached; gtsam hands out a reference
        that later updates change)."""
        return self.derived(("linearisation point",),
                            lambda: gtsam.Values(self.isam.getLinearizationPoint()))

    def derived(self, key: Hashable, compute: Callable[[], Any],
                reads_regions: bool = False) -> Any:
        """``compute()`` once per state and ``key`` until the state changes in place
        (``extend``; or, with ``reads_regions``, a region changed): for values that depend
        on nothing but the state and ``key``. Solver values outlive region changes, so the
        columns ``extend`` derives survive the new node joining its region."""
        cache = self._derived_from_regions if reads_regions else self._derived
        if key not in cache:
            cache[key] = compute()
        return cache[key]

    def marginal_covariances(self, count: int) -> np.ndarray:
        """(count, 3, 3) marginal covariances of nodes 0..count-1 (cached).

        All of them at once (``mapping.covariance.all_marginals``) on a map with many
        loop closures, where iSAM2's one-node-at-a-time marginals are slow; node by node
        otherwise (a chain, or the one new node of a step). Both are exact up to
        rounding, and the choice depends on the state alone, so replays agree.
        """
        cache, isam = self.covariances, self.isam
        missing = count - len(cache)
        if missing > count // 2 and LOOP_CLOSURES_PER_NODE_FOR_TREE * len(self.loop_closures) \
                >= self.node_count:
            cache[:] = list(all_marginals(isam, self.node_count))
        for node in range(len(cache), count):
            cache.append(isam.marginalCovariance(node))
        return np.array(cache[:count]).reshape(count, 3, 3)

    # -- graph and regions -------------------------------------------------------------
    @property
    def node_count(self) -> int:
        return len(self.node_region)

    def pose(self, node: int) -> gtsam.Pose2:
        return self.isam.calculateEstimatePose2(node)

    def linear_pose(self, node: int) -> gtsam.Pose2:
        """``pose(node)``, but for a lazy state with a closure update the solution of its
        linear system (``ClosureUpdate``): what iSAM2 will estimate unless it
        relinearises, up to its wildfire threshold, without building the iSAM2."""
        closure = self._closure_update()
        if closure is None:
            return self.pose(node)
        assert self._base is not None
        return self._base.linearisation_point().atPose2(node).retract(closure.delta(node))

    def poses(self) -> np.ndarray:
        """Estimated (x, y, theta) of every node, one row per node."""
        if self.node_count == 0:
            return np.zeros((0, 3))
        return gtsam.utilities.extractPose2(self.isam.calculateEstimate())[: self.node_count]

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
        parent = list(range(self.node_count))

        def root(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for a, b in self.loop_closures:
            ra, rb = root(a), root(b)
            if ra != rb:
                parent[max(ra, rb)] = min(ra, rb)
        return tuple(root(i) for i in range(self.node_count))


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
    def isam(self) -> gtsam.ISAM2:
        return self.state.isam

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
    def pose_updates(self) -> list[PoseUpdate]:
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


def distinct_states(particles: Iterable[Particle]) -> list[MapState]:
    """The particles' states, each once, in order of first appearance."""
    return list({id(p.state): p.state for p in particles}.values())


def rebuild_isam(updates: Sequence[PoseUpdate]) -> gtsam.ISAM2:
    """A fresh iSAM2 given ``updates`` in order: the same state as the original's."""
    isam = gtsam.ISAM2()
    for update in updates:
        run_update(isam, update)
    return isam


def run_update(isam: gtsam.ISAM2, update: PoseUpdate) -> gtsam.ISAM2Result:
    """``isam.update`` with the update's factor, then bring the estimate up to date.

    iSAM2 solves for its estimate lazily (``calculateEstimate`` back-substitutes only
    where the last updates changed it by more than a threshold), so its state depends on
    when estimates were asked for, not only on the updates. Asking right after each
    update makes it a function of the update list alone, which ``rebuild_isam`` needs.
    """
    result = isam.update(*update.factor_graph())
    isam.calculateEstimatePose2(update.first if update.second is None else update.second)
    return result

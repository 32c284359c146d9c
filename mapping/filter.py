"""The Rao-Blackwellized particle filter over topologies (docs/design.md §6).

Each particle samples the topology (which loop closures are true); given it, the poses
are Gaussian (``mapping.gaussian``), so those are exact per particle. The regions and
their labels are the map's, shared by the particles (``mapping.regions``): they follow
from the stops' evidence and from the closures weighed over all particles.

One step for the new frame (node n) flows one way: the stop's evidence, the particles'
poses and loop closures, then the regions. Particles share their map states
copy-on-write (``mapping.particle``), so step 1 runs once per distinct state, and what
steps 2-3 compute from a state alone (the proposal distribution, the gated density of a
measurement) is computed once per state; only the random choices are per particle:

0. read the stop's evidence (``mapping.evidence``): its sighting's label intervals and
   its label likelihood a, relative to the empty sighting; a sighting the prior source
   refuses leaves the filter untouched;
1. add node n with an odometry factor;
2. propose up to ``proposals`` older nodes from the poses, then up to
   ``semantic_proposals`` more at other places by the labels (``mapping.proposals``;
   judged after the spatial ones, with a generator of the step's own, so the spatial
   proposals draw what the spatial-only filter draws); each proposes its
   place (the class of nodes the particle's closures join), and a place is validated
   once: the validator is asked about the place's latest visit, then, if that one
   does not match, about the proposed nodes of the place (each pair once per step,
   whatever the number of particles asking); a validator that ranks its matches (image
   matching) has each place's match compared with the other proposed places' and it
   counts only when clearly the best. The latest visit is the canonical choice
   because it makes particles that propose the same place test the same pair: they
   reach the same state, where particles that measured different stops of one place
   would each hold their own Gaussian of the same topology (on copies of a looped
   1000-node map: 2 distinct states per step instead of 17, a quarter of the time).
   A returned measurement z with covariance R is gated by the squared Mahalanobis
   distance of z against the prediction ẑ = x_j^{-1} x_n with S = Σ_rel + R (Σ_rel
   from the joint marginal of x_j, x_n: the poses are marginalised, not fixed at their
   means; ``mapping.gaussian``);
3. decide "same place" against "different place". With prior π, detection rate p_d,
   false-match rate p_f, outlier density ρ over relative poses and the semantic
   predictive of the stop's likelihood a under the region of j (label distribution
   m_j) against the map's label frequencies f (``semantic_ratio``):

       same:      π · p_d · N(z; ẑ, S) · Σ_k a_k m_jk
       different: (1 - π) · p_f · ρ · Σ_k a_k f_k

   The ratio r = 1 + same / different is the particle's likelihood of z relative to
   the hypothesis "no loop here" (which every particle implicitly holds for pairs it
   did not propose): the log weight grows by log r, and the closure is sampled with
   its posterior probability 1 - 1/r (an optimal proposal for this choice). The choice
   is made once per place per step, so a particle is not favoured for happening to
   test three stops of one place rather than one, and a place adds one factor: more
   would tie node n to stops the place's closures already tie together.
   Accepted closures go into the Gaussian at once, so the next candidate is judged on
   updated poses;
4. the regions take node n, with the weight of the particles that closed a loop from
   it to each older node (its closure mass);
5. normalise; resample systematically when N_eff < N / 2 (copies share the state).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import gtsam
import numpy as np

from credal.objects import ObjectEvidence
from mapping.closure_validation import (
    LoopClosureValidator,
    RankingValidator,
    measurement_in_data,
)
from mapping.errors import MapInputError
from mapping.evidence import StopEvidence
from mapping.frame import Frame, Pose, RelativeMeasurement
from mapping.geometry import error_vector, gaussian_log_density, pose2, relative_covariance
from mapping.label_prior import LabelPrior
from mapping.odometry import ODOMETRY_SIGMA_FLOOR, ODOMETRY_SIGMA_PER_METRE, odometry_sigmas
from mapping.particle import MapState, Particle, PoseUpdate, distinct_states
from mapping.proposals import (
    Proposal,
    SemanticRatios,
    semantic_distribution,
    semantic_extras,
    spatial_distribution,
)
from mapping.regions import Regions, RegionSettings
from mapping.resampling import (
    effective_sample_size,
    needs_resampling,
    normalized,
    systematic_indices,
)
from mapping.sighting import Sighting

ANCHOR_SIGMAS = (1e-3, 1e-3, 1e-4)
CHI2_3DOF_999 = 16.266


@dataclass(frozen=True)
class FilterSettings:
    """Parameters of the filter; defaults suit indoor tours with stops a few metres apart."""

    particles: int = 20
    proposals: int = 5
    semantic_proposals: int = 1
    min_gap: int = 2
    odometry_sigma_floor: tuple[float, float, float] = ODOMETRY_SIGMA_FLOOR
    odometry_sigma_per_metre: tuple[float, float, float] = ODOMETRY_SIGMA_PER_METRE
    gate: float = CHI2_3DOF_999
    prior_same_place: float = 0.2
    detection_rate: float = 0.8
    false_match_rate: float = 0.05
    outlier_area: float = 400.0
    monte_carlo_samples: int = 32
    regions: RegionSettings = field(default_factory=RegionSettings)

    def __post_init__(self) -> None:
        if (self.particles < 1 or self.proposals < 0 or self.semantic_proposals < 0
                or self.min_gap < 1):
            raise MapInputError("particles >= 1, proposals >= 0, semantic_proposals >= 0 "
                                "and min_gap >= 1 are required")
        for name in ("prior_same_place", "detection_rate",
                     "false_match_rate"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise MapInputError(f"{name} must be in [0, 1], got {getattr(self, name)}")


@dataclass(frozen=True)
class StepInfo:
    """What one step did, seen over all particles (before any resampling):
    ``closure_probability`` maps an older node to the weight of the particles that
    closed a loop from the new node to it."""

    node: int
    closure_probability: dict[int, float]
    effective_sample_size: float
    resampled: bool


class ParticleFilter:
    """The particles, the frames seen so far and the step. Deterministic given ``seed``."""

    def __init__(
        self,
        label_prior: LabelPrior,
        settings: FilterSettings | None = None,
        validator: LoopClosureValidator = measurement_in_data,
        seed: int = 0,
    ) -> None:
        self.settings = settings or FilterSettings()
        self.label_prior = label_prior
        self.validator = validator
        self.rng = np.random.default_rng(seed)
        self.standard_normals = self.rng.standard_normal((self.settings.monte_carlo_samples, 2))
        start = MapState()  # all particles begin in one state
        self.particles = [Particle(start) for _ in range(self.settings.particles)]
        self.frames: list[Frame] = []
        self.regions = Regions(label_prior, self.settings.regions)
        self._semantic_rng: np.random.Generator | None = None
        """The semantic extras' generator of the step (``_extras_generator``)."""

    @property
    def weights(self) -> np.ndarray:
        return normalized(np.array([p.log_weight for p in self.particles]))

    def step(self, frame: Frame, detections: Sequence[ObjectEvidence] | None = None
             ) -> StepInfo:
        """Add ``frame``. ``detections``: its objects with their likelihoods (counted, they
        must be ``frame.objects``); None: ``frame.objects``, every detection sure. Only
        the counts are kept in ``frames``: the likelihoods live on in the regions."""
        node = len(self.frames)
        if frame.index != node:
            raise MapInputError(f"frame index {frame.index} out of order: expected {node}")
        sighting = Sighting.of(frame.objects if detections is None else detections)
        if detections is not None and sighting.counts != Sighting.of(frame.objects).counts:
            raise MapInputError(f"frame {frame.index}: detections {list(detections)} do not "
                                f"count as its objects {frame.objects}")
        evidence = StopEvidence.read(sighting, self.label_prior)
        self.frames.append(frame)
        for state in distinct_states(self.particles):
            self._add_pose(state, frame)
        measurements: dict[int, RelativeMeasurement | None] = {}  # the validator's, per old node
        semantic = SemanticRatios(self.regions, evidence.likelihood)
        self._semantic_rng = self._extras_generator()
        closures = [self._close_loops(p, frame, semantic, measurements)
                    for p in self.particles]
        weights = self.weights
        resample = needs_resampling(weights)
        info = StepInfo(node, _closure_probability(closures, weights),
                        effective_sample_size(weights), resample)
        self.regions.observe(evidence, frame.odometry, info.closure_probability)
        if resample:
            self._resample(weights)
        return info

    def _extras_generator(self) -> np.random.Generator:
        """A generator for the step's semantic extras, seeded from the main generator's
        state at the step's start: it draws nothing from the main stream (the spatial
        proposals and their closures are the spatial-only filter's) and needs no state
        of its own in snapshots."""
        state = self.rng.bit_generator.state["state"]
        return np.random.default_rng([int(state["state"]) % 2**64, int(state["inc"]) % 2**64,
                                      len(self.frames)])

    # -- one state: the part of a step that does not depend on chance ------------------
    def _add_pose(self, state: MapState, frame: Frame) -> None:
        """Add the frame's node with its odometry factor, for all the state's particles
        at once."""
        node = frame.index
        if node == 0:
            state.extend(PoseUpdate(0, None, frame.odometry, ANCHOR_SIGMAS, frame.odometry))
            return
        motion = pose2(self.frames[node - 1].odometry).between(pose2(frame.odometry))
        initial = state.pose(node - 1).compose(motion)
        state.extend(PoseUpdate(node - 1, node, _xyt(motion), self._odometry_sigmas(motion),
                                _xyt(initial)))

    def _odometry_sigmas(self, motion: gtsam.Pose2) -> Pose:
        length = float(np.hypot(motion.x(), motion.y()))
        return odometry_sigmas(self.settings.odometry_sigma_floor,
                               self.settings.odometry_sigma_per_metre, length)

    # -- one particle: its proposals and their chances --------------------------------
    def _close_loops(
        self, particle: Particle, frame: Frame, semantic: SemanticRatios,
        measurements: dict[int, RelativeMeasurement | None],
    ) -> list[int]:
        node = frame.index
        candidates = np.arange(0, node - self.settings.min_gap + 1)
        if len(candidates) == 0 or self.settings.proposals == 0:
            return []
        state = particle.state
        proposal = state.derived(("proposal", node), lambda: Proposal(
            spatial_distribution(state, node, candidates, self.standard_normals)))
        chosen = proposal.draw(self.rng, min(self.settings.proposals, proposal.support))
        latest = state.derived(("latest visits", len(candidates)),
                               lambda: latest_visits(state.places(), len(candidates)))
        places = state.places()
        extras = np.zeros(0, dtype=np.int64)
        if self.settings.semantic_proposals and self._semantic_rng is not None:
            semantic_proposal = state.derived(("semantic proposal", node), lambda: Proposal(
                semantic_distribution(state, node, semantic, candidates,
                                      self.standard_normals)))
            extras = semantic_extras(semantic_proposal, chosen, places, self._semantic_rng,
                                     self.settings.semantic_proposals)
        accepted: list[int] = []
        # the spatial proposals are judged first and with the main generator, as the
        # spatial-only filter judges them; the semantic extras after, with their own
        for drawn, rng in ((chosen, self.rng), (extras, self._semantic_rng)):
            if len(drawn):
                accepted += self._judge(particle, frame, semantic, measurements, drawn,
                                        latest, places, rng)
        return accepted

    def _judge(self, particle: Particle, frame: Frame, semantic: SemanticRatios,
               measurements: dict[int, RelativeMeasurement | None], chosen: np.ndarray,
               latest: np.ndarray, places: np.ndarray, rng: np.random.Generator | None
               ) -> list[int]:
        """Validate the proposed places (each once: its latest visit first), gate the
        measurements and decide each closure (module docstring, steps 2-3)."""
        node = frame.index
        proposed: dict[int, list[int]] = {}  # per place, its proposed nodes
        for j in sorted(int(j) for j in chosen):
            proposed.setdefault(int(places[j]), []).append(j)
        tried = {place: list(dict.fromkeys([int(latest[place]), *proposed[place]]))
                 for place in sorted(proposed, key=lambda p: latest[p])}
        found = {place: self._measured(frame, olds, measurements)
                 for place, olds in tried.items()}
        accepted: list[int] = []
        for place, measured in found.items():
            if measured is None or not self._clearly_best(frame, place, measured[0], tried,
                                                          measurements):
                continue
            old, measurement = measured
            log_density = self._gated_log_density(particle.state, old, node, measurement)
            if log_density is None:
                continue
            if self._decide(particle, log_density, float(semantic.of_node[old]),
                            rng or self.rng):
                self._add_closure(particle, old, node, measurement)
                accepted.append(old)
        return accepted

    def _measured(self, frame: Frame, olds: Iterable[int],
                  measurements: dict[int, RelativeMeasurement | None]
                  ) -> tuple[int, RelativeMeasurement] | None:
        """The first of ``olds`` the validator finds a measurement to, with it. The
        validator is asked about each pair once per step (``measurements``), however many
        particles propose it: image matching costs milliseconds a pair."""
        for old in olds:
            if old not in measurements:
                measurements[old] = self.validator(frame, self.frames[old])
            measurement = measurements[old]
            if measurement is not None:
                return old, measurement
        return None

    def _clearly_best(self, frame: Frame, place: int, old: int, tried: dict[int, list[int]],
                      measurements: dict[int, RelativeMeasurement | None]) -> bool:
        """Whether a ranking validator (``mapping.closure_validation.RankingValidator``)
        finds its match with ``old`` clearly better than with the stops of the other
        proposed places it was asked about; validators without a ranking always do."""
        if not isinstance(self.validator, RankingValidator):
            return True
        rivals = [self.frames[o] for other, olds in tried.items() if other != place
                  for o in olds if o in measurements]
        return self.validator.clearly_best(frame, self.frames[old], rivals)

    def _gated_log_density(
        self, state: MapState, old: int, node: int, measurement: RelativeMeasurement
    ) -> float | None:
        """log N(z; ẑ, S) of the measurement, or None when the gate rejects it (once per
        state and measurement)."""

        def compute() -> float | None:
            predicted = state.pose(old).between(state.pose(node))
            joint = state.gaussian.joint(old, node)
            innovation = relative_covariance(predicted, joint) + np.diag(
                np.square(measurement.sigmas)
            )
            log_density, mahalanobis2 = gaussian_log_density(
                error_vector(predicted, pose2(measurement.pose)), innovation
            )
            return None if mahalanobis2 > self.settings.gate else log_density

        return state.derived(("gate", old, node, measurement), compute)

    def _decide(self, particle: Particle, log_density: float, semantic_ratio: float,
                rng: np.random.Generator) -> bool:
        """Weigh "node is at the place of old" against "a different place" (the measured
        density and the semantic ratio of old's region); sample it."""
        s = self.settings
        log_same = (math.log(s.prior_same_place * s.detection_rate) + log_density
                    + math.log(semantic_ratio))
        log_different = math.log(
            max((1.0 - s.prior_same_place) * s.false_match_rate, 1e-300)
            / (s.outlier_area * 2.0 * math.pi)
        )
        log_ratio = float(np.logaddexp(0.0, log_same - log_different))
        particle.log_weight += log_ratio
        return bool(rng.random() < -math.expm1(-log_ratio))

    def _add_closure(
        self, particle: Particle, old: int, node: int, measurement: RelativeMeasurement
    ) -> None:
        """Move the particle to the state with the closure (the same child state for
        every particle of its state that takes the same closure)."""
        particle.state = particle.state.after(
            PoseUpdate(old, node, measurement.pose, measurement.sigmas))

    def _resample(self, weights: np.ndarray) -> None:
        """Copies share their state (copy-on-write, ``mapping.particle``)."""
        indices = systematic_indices(weights, float(self.rng.random()))
        self.particles = [Particle(self.particles[i].state) for i in indices]


def latest_visits(places: np.ndarray, count: int) -> np.ndarray:
    """Entry p: the latest of nodes 0..count-1 in place p (``MapState.places`` labels a
    place by its smallest node), -1 for the labels of no such place."""
    latest = np.full(len(places), -1)
    np.maximum.at(latest, places[:count], np.arange(count))
    return latest


def _xyt(pose: gtsam.Pose2) -> Pose:
    return (pose.x(), pose.y(), pose.theta())


def _closure_probability(
    closures: Sequence[list[int]], weights: np.ndarray
) -> dict[int, float]:
    mass: dict[int, float] = {}
    for accepted, weight in zip(closures, weights, strict=True):
        for old in accepted:
            mass[old] = mass.get(old, 0.0) + float(weight)
    return mass

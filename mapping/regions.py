"""Region segmentation of a particle's nodes: label continuity, place proximity, merging.

A region is one place individual of the ontology: every object detected at any of its
nodes is its content (``Region.objects``, the largest count seen at one node). Its
credal part of the Dirichlet is the IDM inversion of the label intervals of those
objects (with their detections' likelihoods, below), ``α = s/K + evidence(objects)``
(``LabelPrior``), so the region's posterior and the interval the service reports for it
(``P(Office | region 3)``) come from the same classification. A stop's objects are a
partial view of the place: an office stop that misses the cabinet classifies as a
classroom, and summing the stops' pseudo-counts let such views outvote the full ones;
the classification of the union does not, and one spurious object moves it little
(``contains`` is not observed, so a chair in a hallway lowers Hallway's upper bound only
softly).

Detections may come with likelihood bounds (``ObjectEvidence``). Per concept the region
keeps the stop with the largest count and, with it, that stop's likelihoods (the first
such stop on a tie): the count is the best guess of how many instances there are, and
the likelihoods say how sure the detector was of exactly those instances. Mixing
instances of several stops (say the most confident ones) would pair a count from one
view with confidences from another and let repeated doubtful sightings of one object
pass for a sure one; stops are not independent views of the same instances. Doubt
weakens what each instance says: when the objects all argue for one label, the region's
label distribution ends closer to uniform than with sure detections; doubting the one
object that tells two labels apart (an office's cabinet) leans to the other label
instead, as the classifier does. Counts-only input behaves as sure detections do.

A new node stays in the current region (the previous node's) unless

* its objects argue for another area. With ``a`` the node's own credal point
  (``LabelPrior.point``, a likelihood over labels) and ``m`` the region's label
  distribution (its Dirichlet mean), "the node is in the region" explains the node by
  ``Σ_k a_k m_k`` and "the node starts an area of its own label" at best by
  ``max_k a_k``. The node starts a new region when that generalised likelihood ratio

      Λ = max_k a_k / Σ_k a_k m_k

  reaches the prior odds against a change, ``DECISIVE_ODDS = (1 - h) / h`` with
  ``h = CHANGE_PROBABILITY`` the prior probability that a stop starts a new area: the
  posterior odds of a new area are then at least even. h = 1/3 (areas of three stops
  on average: rooms one or two stops deep, hallway runs of a few stops between doors)
  gives 2. A region decided on label r (m one-hot) gives the plain ratio a_b / a_r;
  an undecided region (one lone door so far) is judged by every label it might be. An
  ambiguous stop (a lone door, nothing seen) has a flat ``a`` and Λ near 1: it
  continues the current area (docs/design.md section 4, continuity). Interval dominance
  would be the credal test, but the classifier's lower bounds are often all zero,
  which would never split anything. A region without any evidence yet absorbs the
  node; or
* it is farther than ``region_gap`` from the previous node (the robot jumped).

A one-stop undecided region followed by a stop that fits the area before it was a blip
(a spurious detection) and the walk continues in that area. A loop closure that joins
nodes of two regions merges them (``join``) when they can be one area.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from mapping.label_prior import LabelPrior, Objects, Sightings, counts_of, query_of, sightings_of
from mapping.particle import MapState, Region

CHANGE_PROBABILITY = 1.0 / 3.0
DECISIVE_ODDS = (1.0 - CHANGE_PROBABILITY) / CHANGE_PROBABILITY


def choose_region(
    particle: MapState, objects: Objects, label_prior: LabelPrior,
    step_length: float, region_gap: float,
) -> Region:
    """The region the particle's next node goes to (created if new; see module docs).

    A blip, one undecided stop between stops of one area (a spurious detection in a
    hallway), does not split the area: the stop after it returns to the area before.
    """
    if particle.node_count == 0:
        return particle.new_region(label_prior.base)
    current = particle.region_of(particle.node_count - 1)
    if step_length > region_gap:
        return particle.new_region(label_prior.base)
    if _is_blip(particle, current):
        before = particle.region_of(particle.node_count - 2)
        if region_label(before) is not None and not starts_new_region(objects, before,
                                                                      label_prior):
            return before
    if not starts_new_region(objects, current, label_prior):
        return current
    return particle.new_region(label_prior.base)


def _is_blip(particle: MapState, region: Region) -> bool:
    """The region is the last node alone, undecided, after an earlier node."""
    last = particle.node_count - 1
    return last >= 1 and region.nodes == [last] and region_label(region) is None


def starts_new_region(
    node_objects: Objects, region: Region, label_prior: LabelPrior
) -> bool:
    """The node's objects argue against the region (module docstring)."""
    if has_no_evidence(region) or not sightings_of(node_objects):
        return False
    return argues_against(label_prior.point(node_objects), region.label_distribution)


def argues_against(likelihood: np.ndarray, region: np.ndarray) -> bool:
    """True when the generalised likelihood ratio of "an area of the node's own best
    label" against "the area whose labels are distributed as ``region``" reaches
    ``DECISIVE_ODDS``."""
    return float(np.max(likelihood)) >= DECISIVE_ODDS * float(np.dot(likelihood, region))


def has_no_evidence(region: Region) -> bool:
    """The region's Dirichlet is still the symmetric prior."""
    return bool(np.allclose(region.dirichlet, region.dirichlet[0]))


def region_label(region: Region) -> int | None:
    """The region's label once it is decided, else None: decided when its best label is
    at least ``DECISIVE_ODDS`` times as probable as the runner-up, the odds that also
    make a stop start a new area."""
    distribution = region.label_distribution
    best = int(np.argmax(distribution))
    runner_up = float(np.max(np.delete(distribution, best), initial=0.0))
    return best if distribution[best] >= DECISIVE_ODDS * runner_up else None


def add_node(
    particle: MapState, region: Region, objects: Objects, label_prior: LabelPrior
) -> None:
    """Put the particle's next node in ``region``; its Dirichlet becomes that of the
    region's objects, the node's included (module docstring)."""
    region = particle.writable_region(region.id)
    particle.node_region.append(region.id)
    region.nodes.append(particle.node_count - 1)
    _set_sightings(region, _largest([region.sightings, sightings_of(objects)]), label_prior)


def join(particle: MapState, old: int, node: int, label_prior: LabelPrior) -> Region:
    """A loop closure says ``node`` is at the place of ``old``: merge their regions if
    they can be one area (``can_be_one_area``).

    Two regions of different kinds stay apart: a loop closure at a doorway links a room
    and a hallway without making them one area.
    """
    source, target = particle.node_region[node], particle.node_region[old]
    if source == target or not can_be_one_area(particle.regions[source],
                                               particle.regions[target]):
        return particle.regions[source]
    return _merge(particle, source, target, label_prior)


def can_be_one_area(a: Region, b: Region) -> bool:
    """Neither region's label distribution argues against the other's, by the test that
    splits regions applied both ways (each distribution in turn as the likelihood); a
    region without evidence fits any."""
    if has_no_evidence(a) or has_no_evidence(b):
        return True
    first, second = a.label_distribution, b.label_distribution
    return not (argues_against(first, second) or argues_against(second, first))


def _merge(particle: MapState, a: int, b: int, label_prior: LabelPrior) -> Region:
    """Merge regions ``a`` and ``b`` into the older one (smaller id): one place, whose
    objects are both regions' and whose credal part is the prior of those objects; the
    language parts add up, as the shares of anchor nodes do
    (``mapping.language_anchoring``)."""
    keep, gone = particle.writable_region(min(a, b)), particle.regions.pop(max(a, b))
    for node in gone.nodes:
        particle.node_region[node] = keep.id
    keep.nodes = sorted(keep.nodes + gone.nodes)
    _set_sightings(keep, _largest([keep.sightings, gone.sightings]), label_prior)
    if gone.language is not None:
        keep.language = gone.language if keep.language is None else keep.language + gone.language
    return keep


def _set_sightings(region: Region, sightings: Sightings, label_prior: LabelPrior) -> None:
    """Make ``sightings`` the region's objects and its credal part their prior."""
    region.objects = counts_of(sightings)
    region.likelihoods = {name: instances for name, instances in sightings.items()
                          if any(item is not None for item in instances)}
    region.alpha = label_prior.base + label_prior.evidence(query_of(sightings))


def _largest(views: Iterable[Sightings]) -> Sightings:
    """Per concept, the instances of the first view with the largest count (module docs)."""
    largest: Sightings = {}
    for view in views:
        for name, instances in view.items():
            if len(instances) > len(largest.get(name, ())):
                largest[name] = instances
    return largest

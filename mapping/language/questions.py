"""Yes/no questions about referents: templates, expected information gain, cost.

A question about a referent is worth the mutual information of its answer and the
referent's region, minus the cost of bothering the person (recent questions, questions
already asked about that referent); one that would teach less than ``minimum_gain``
bits is not worth a person's time at all. Questions are phrased as a person asks them:
"Is the lab behind me?", "Is the room on my left the kitchen?", "Is the kitchen near an
office?". The templates, the gain and the cost: docs/design.md §7.6.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mapping.language.grounding import Referent, entropy_bits
from mapping.language.lexicon import Reading, concept_words
from mapping.language.phrases import PATH_WORDS
from mapping.language.sentences import Phrase, Relation
from mapping.language.understanding import Predicate
from mapping.language.view import MapView


@dataclass(frozen=True)
class QuestionCosts:
    """The cost of bothering the person, in bits (see the module docstring); seconds."""

    recency_cost: float = 0.5
    recency_time: float = 30.0
    repeat_cost: float = 0.1
    minimum_score: float = 0.01
    minimum_gain: float = 0.15
    """Bits a question must be expected to teach: a near-certain place is not asked about."""

    def cost(self, now: float, last_asked: float | None, asked_about: int) -> float:
        recency = 0.0
        if last_asked is not None:
            recency = self.recency_cost * math.exp(-max(now - last_asked, 0.0)
                                                   / self.recency_time)
        return recency + self.repeat_cost * asked_about


@dataclass(frozen=True)
class Question:
    """A question to put to the person; answer it with ``LanguageModel.answer(id, yes)``."""

    id: str
    text: str
    referent: str
    relation: Relation
    landmark: str | None
    """The landmark's phrase ("an office", "the kitchen"), None when it is the robot."""
    region: int | None
    """The region pointed at (relation THERE), else None."""
    gain: float
    cost: float
    asked_at: float


@dataclass(frozen=True)
class Probe:
    """What a question asks (``predicate``) and how (``template``, with ``{figure}``)."""

    predicate: Predicate
    template: str

    def text(self, referent: Referent) -> str:
        return self.template.format(figure=spoken(referent.reading.phrase))


ROBOT_PROBES = (
    Probe(Predicate(Relation.HERE), "Is this {figure}?"),
    Probe(Predicate(Relation.NEAR), "Is {figure} near here?"),
    Probe(Predicate(Relation.FRONT), "Is {figure} ahead of me?"),
    Probe(Predicate(Relation.BEHIND), "Is {figure} behind me?"),
    Probe(Predicate(Relation.LEFT), "Is {figure} on my left?"),
    Probe(Predicate(Relation.RIGHT), "Is {figure} on my right?"),
)
"""Questions about the referent and the robot, asked from where the robot is now."""

_OWNERS_SPOKEN_BACK = {"my": "your", "our": "your", "your": "my"}
_SECTORS = ("ahead of me", "on my left", "behind me", "on my right")
_RANKS = ("nearest", "second", "third")
_POINTABLE = 0.5
"""Metres: a region closer to the robot than this has no side to point at."""


def spoken(phrase: Phrase) -> str:
    """The phrase as the robot says it back: "the kitchen", "your office", "room 204"."""
    words = list(phrase.words)
    if words and words[0].lower() in _OWNERS_SPOKEN_BACK:
        return " ".join([_OWNERS_SPOKEN_BACK[words[0].lower()], *words[1:]])
    return ("the " if phrase.definite else "") + " ".join(words)


def probes_for(
    referent: Referent, view: MapView, named: Sequence[Reading], labels: Sequence[str]
) -> list[Probe]:
    """Every question about ``referent`` from the robot's pose in ``view``: about the
    robot, pointing at each region, near each other named place and each label."""
    landmarks = [*named, *(label_reading(label) for label in labels)]
    return [*ROBOT_PROBES, *pointing_probes(view, _noun(referent)),
            *(landmark_probe(landmark) for landmark in landmarks)]


def landmark_probe(landmark: Reading) -> Probe:
    return Probe(Predicate(Relation.NEAR, (landmark,)),
                 f"Is {{figure}} near {spoken(landmark.phrase)}?")


def pointing_probes(view: MapView, noun: str = "room") -> list[Probe]:
    """"Is the room on my left the kitchen?": one per region but the robot's own.

    The robot points (or turns) at the region; the words say which way, in the 90°
    sectors of the robot's heading, and which one when a sector holds several ("the
    second room on my left", by distance; beyond the third there is no question).
    """
    x, y, heading = view.pose
    by_sector: dict[int, list[tuple[float, int]]] = {}
    for region in view.regions:
        dx, dy = region.position[0] - x, region.position[1] - y
        distance = float(np.hypot(dx, dy))
        if region.id == view.current_region or distance < _POINTABLE:
            continue
        sector = int(np.round(_wrapped(np.arctan2(dy, dx) - heading) / (np.pi / 2))) % 4
        by_sector.setdefault(sector, []).append((distance, region.id))
    probes = []
    for sector, members in sorted(by_sector.items()):
        members.sort()
        for rank, (_, region_id) in enumerate(members[:len(_RANKS)]):
            which = "the" if len(members) == 1 else f"the {_RANKS[rank]}"
            probes.append(Probe(Predicate(Relation.THERE, target=region_id),
                                f"Is {which} {noun} {_SECTORS[sector]} {{figure}}?"))
    return probes


def _noun(referent: Referent) -> str:
    """What the robot calls a region it points at: a hall when a hall is asked about."""
    label = referent.label or ""
    return "hall" if any(word in label.lower() for word in PATH_WORDS) else "room"


def _wrapped(angle: float) -> float:
    return float(np.angle(np.exp(1j * angle)))


def label_reading(label: str) -> Reading:
    """A landmark that is any region of ``label``: "an office"."""
    words = concept_words(label)
    article = "an" if words[0][0] in "aeiou" else "a"
    return Reading(Phrase((article, *words), 0, False), label, None)


def information_gain(posterior: np.ndarray, p_yes_given_region: np.ndarray) -> float:
    """Expected entropy reduction (bits) of ``posterior`` by a yes/no answer."""
    joint_yes = posterior * p_yes_given_region
    joint_no = posterior - joint_yes
    expected = 0.0
    for joint in (joint_yes, joint_no):
        mass = float(joint.sum())
        if mass > 0.0:
            expected += mass * entropy_bits(joint / mass)
    return entropy_bits(posterior) - expected

"""Yes/no questions about referents: templates, expected information gain, cost.

A question about a referent is worth the mutual information of its answer and the
referent's region, minus the cost of bothering the person (recent questions, questions
already asked about that referent). The templates, the gain and the cost:
docs/design.md §7.6.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mapping.language.grounding import Predicate, entropy_bits
from mapping.language.lexicon import Reading
from mapping.language.sentences import Phrase, Relation
from mapping.language.view import MapView


@dataclass(frozen=True)
class QuestionCosts:
    """The cost of bothering the person, in bits (see the module docstring); seconds."""

    recency_cost: float = 0.5
    recency_time: float = 30.0
    repeat_cost: float = 0.1
    minimum_score: float = 0.01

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
    """The landmark's phrase ("the office"), None when it is the robot."""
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

    def text(self, phrase: str) -> str:
        return self.template.format(figure=phrase)


ROBOT_PROBES = (
    Probe(Predicate(Relation.HERE), "Is this {figure}?"),
    Probe(Predicate(Relation.NEAR), "Is {figure} near me?"),
    Probe(Predicate(Relation.FRONT), "Is {figure} in front of me?"),
    Probe(Predicate(Relation.BEHIND), "Is {figure} behind me?"),
    Probe(Predicate(Relation.LEFT), "Is {figure} to my left?"),
    Probe(Predicate(Relation.RIGHT), "Is {figure} to my right?"),
)
"""Questions about the referent and the robot, asked from where the robot is now."""


def landmark_probe(landmark: Reading) -> Probe:
    return Probe(Predicate(Relation.NEAR, landmark), f"Is {{figure}} near {landmark.phrase.text}?")


def pointing_probes(view: MapView) -> list[Probe]:
    """"Is the kitchen the place 6 m to my left?": one per region but the robot's own.

    The robot points (or turns) at the region; the words say which way and how far, in
    the 90° sectors of the robot's heading.
    """
    x, y, heading = view.pose
    probes = []
    for region in view.regions:
        if region.id == view.current_region:
            continue
        dx, dy = region.position[0] - x, region.position[1] - y
        side = _SECTORS[int(np.round(_wrapped(np.arctan2(dy, dx) - heading) / (np.pi / 2))) % 4]
        probes.append(Probe(Predicate(Relation.THERE, target=region.id),
                            f"Is {{figure}} the place {np.hypot(dx, dy):.0f} m {side}?"))
    return probes


_SECTORS = ("ahead of me", "to my left", "behind me", "to my right")


def _wrapped(angle: float) -> float:
    return float(np.angle(np.exp(1j * angle)))


def label_reading(label: str) -> Reading:
    """A landmark that is any region of ``label``: "the office"."""
    return Reading(Phrase((label.lower(),), 0, True), label, None)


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

"""A simulated floor and a scripted person who describes it and answers questions.

For tests and benchmarks: ``simulated_layout`` makes a region per room of
``mapping.simulator``'s floor plan (and one for the hallway) with a noisy label
distribution; the ``Speaker`` knows the truth, judges relations with crisp rules of its
own (so tests do not check the model against itself) and names each room
"<owner>'s <label word>", the words its labels' places file has for them
(``Lexicon.words_for``); in plain words ("Ana's office is to your left", the file's first
word) or, drawn from a seed, as a guide speaks ("um, on the left is Ana's lab", "welcome
to Bo's lecture hall", any of the file's words)
(docs/benchmarks.md, "language").
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from mapping.language.lexicon import Lexicon, concept_words
from mapping.language.model import Grounding, LanguageModel
from mapping.language.questions import Question
from mapping.language.sentences import Relation
from mapping.language.view import MapView, Pose, Position, RegionView, fuse
from mapping.simulator import LABELS, SimulationSettings, floor_plan
from ontology.errors import InternalError

HALLWAY_REGION = 0
OWNERS = ("Ana", "Bo", "Chen", "Dara", "Eli", "Femi", "Gus", "Hana", "Ivo", "Jun")
_SIDES = {Relation.FRONT: 0.0, Relation.LEFT: np.pi / 2, Relation.BEHIND: np.pi,
          Relation.RIGHT: -np.pi / 2}
_PHRASES = {Relation.FRONT: "in front of you", Relation.LEFT: "to your left",
            Relation.BEHIND: "behind you", Relation.RIGHT: "to your right"}
_GUIDE_SIDES = {Relation.FRONT: ("in front of you", "straight ahead", "up ahead"),
                Relation.LEFT: ("to your left", "on the left", "on your left-hand side"),
                Relation.BEHIND: ("behind you", "right behind us"),
                Relation.RIGHT: ("to your right", "on the right")}
_GUIDE_EGOCENTRIC = ("okay, so this is {name}", "welcome to {name}", "here we have {name}",
                     "we're now standing in {name}", "and this room is {name}")
_GUIDE_ALLOCENTRIC = ("{name} is {side}", "um, {side} is {name}", "{side}, you'll find {name}",
                      "and {name} is just {side}", "so {name}'s {side}")


@dataclass(frozen=True)
class Layout:
    """True region positions and labels, hallway stops, and the baseline distributions."""

    labels: tuple[str, ...]
    positions: dict[int, Position]
    truth: dict[int, str]
    stops: tuple[Pose, ...]
    baseline: dict[int, dict[str, float]]

    @property
    def rooms(self) -> list[int]:
        return [rid for rid in self.positions if rid != HALLWAY_REGION]

    def drifted(self, sigma: float, rng: np.random.Generator) -> Layout:
        """The same floor as a map before a loop closure sees it: positions off by N(0, σ²)."""
        moved = {rid: (x + float(rng.normal(0, sigma)), y + float(rng.normal(0, sigma)))
                 for rid, (x, y) in self.positions.items()}
        return replace(self, positions=moved)

    def view(self, pose: Pose, current_region: int = HALLWAY_REGION) -> MapView:
        return MapView(tuple(RegionView(rid, self.positions[rid], self.baseline[rid])
                             for rid in self.positions), pose, current_region)


def simulated_layout(seed: int, confidence: float = 2.0) -> Layout:
    rng = np.random.default_rng(seed)
    places = floor_plan(SimulationSettings(), rng)
    positions: dict[int, Position] = {}
    truth: dict[int, str] = {}
    for region in sorted({place.region for place in places}):
        members = [place for place in places if place.region == region]
        centre = np.mean([place.position for place in members], axis=0)
        positions[region] = (float(centre[0]), float(centre[1]))
        truth[region] = members[0].label
    ring = [place.position for place in places if place.region == HALLWAY_REGION]
    stops = tuple((x, y, float(np.arctan2(ny - y, nx - x)))
                  for (x, y), (nx, ny) in zip(ring, ring[1:] + ring[:1], strict=True))
    baseline = {}
    for region, label in truth.items():
        alpha = 1.0 + confidence * np.array([lab == label for lab in LABELS], dtype=float)
        baseline[region] = dict(zip(LABELS, map(float, rng.dirichlet(alpha)), strict=True))
    return Layout(LABELS, positions, truth, stops, baseline)


class Speaker:
    """A person who knows ``layout`` and says true things about it."""

    def __init__(self, layout: Layout, near_distance: float = 4.5,
                 guide: np.random.Generator | None = None) -> None:
        """``guide``: speak as a guide does, phrasings and place words drawn from it."""
        self.layout = layout
        self.near_distance = near_distance
        self._guide = guide
        lexicon = Lexicon(layout.labels)
        self._words = {rid: lexicon.words_for(label)[0] if guide is None
                       else str(guide.choice(lexicon.words_for(label)))
                       for rid, label in layout.truth.items()}
        self._names = {self.name_of(rid).lower(): rid for rid in layout.rooms}

    def name_of(self, region: int) -> str:
        return f"{OWNERS[region % len(OWNERS)]}'s {self._words[region]}"

    def egocentric(self, region: int) -> str:
        if self._guide is None:
            return f"this is {self.name_of(region)}"
        return str(self._guide.choice(_GUIDE_EGOCENTRIC)).format(name=self.name_of(region))

    def allocentric(self, region: int, pose: Pose) -> str:
        """"<name> is <side> you", the side whose 90° sector holds the region."""
        side = min(_SIDES, key=lambda rel: abs(_angle(self._bearing(region, pose)
                                                       - pose[2] - _SIDES[rel])))
        if self._guide is None:
            return f"{self.name_of(region)} is {_PHRASES[side]}"
        template = str(self._guide.choice(_GUIDE_ALLOCENTRIC))
        return template.format(name=self.name_of(region),
                               side=str(self._guide.choice(_GUIDE_SIDES[side])))

    def answer(self, question: Question, pose: Pose, current_region: int) -> bool:
        """The truthful answer, asked at ``pose``; only about rooms this speaker named."""
        target = self._names[question.referent]
        if question.relation is Relation.HERE:
            return target == current_region
        if question.relation is Relation.THERE:
            return target == question.region
        if question.landmark is None:
            if question.relation is Relation.NEAR:
                return self._distance(target, pose[:2]) < self.near_distance
            offset = _angle(self._bearing(target, pose) - pose[2] - _SIDES[question.relation])
            return abs(offset) <= np.pi / 4
        if question.relation is not Relation.NEAR:
            raise InternalError(f"the speaker only judges 'near' landmarks: {question.text}")
        return any(self._distance(target, self.layout.positions[other]) < self.near_distance
                   for other in self._landmark_regions(question.landmark) if other != target)

    def _landmark_regions(self, phrase: str) -> list[int]:
        words = phrase.lower()
        for article in ("the ", "an ", "a "):
            words = words.removeprefix(article)
        if words in self._names:
            return [self._names[words]]
        return [rid for rid, label in self.layout.truth.items()
                if " ".join(concept_words(label)) == words]

    def _bearing(self, region: int, pose: Pose) -> float:
        x, y = self.layout.positions[region]
        return float(np.arctan2(y - pose[1], x - pose[0]))

    def _distance(self, region: int, point: Sequence[float]) -> float:
        x, y = self.layout.positions[region]
        return float(np.hypot(x - point[0], y - point[1]))


def _angle(value: float) -> float:
    """``value`` wrapped to (-π, π]."""
    return float(np.angle(np.exp(1j * value)))


@dataclass(frozen=True)
class SessionResult:
    """Label accuracy over all regions, and each allocentric referent's entropy trace.

    ``accuracy_stale`` scores the evidence grounded on the (drifted) map the dialogue
    saw, ``accuracy_with`` the evidence re-grounded on the true positions afterwards.
    """

    accuracy_without: float
    accuracy_stale: float
    accuracy_with: float
    true_region_stale: float
    true_region_with: float
    """Mean grounding probability of the true room, over allocentric descriptions."""
    entropies: tuple[tuple[float, ...], ...]
    """Per allocentric description: its grounding entropy (bits) right after it, and after
    each chance to ask that followed it (a question, usually about it, or none when no
    question was worth asking)."""
    questions_asked: int


def scripted_session(
    layout: Layout, seed: int, questions: int = 3, egocentric_rate: float = 0.3,
    seconds_between_questions: float = 60.0, drift: float = 0.0, guide: bool = False,
) -> SessionResult:
    """Describe every room once, ask up to ``questions`` questions after each allocentric
    description, and score the fused labels against the truth.

    Egocentric sentences are said standing in the room (at its centroid); allocentric ones
    from a hallway stop within ``IN_SIGHT`` metres, facing along the hallway. The model
    sees region positions off by ``drift`` metres (a map before its loop closure) until
    the end, when it re-grounds on the true ones; the speaker always knows the truth, and
    speaks as a guide when ``guide`` is set.
    """
    rng = np.random.default_rng(seed)
    speaker = Speaker(layout, guide=np.random.default_rng([seed, 2]) if guide else None)
    model = LanguageModel(layout.labels)
    seen = layout.drifted(drift, np.random.default_rng([seed, 1])) if drift > 0 else layout
    now, traces, described, asked = 0.0, [], {}, 0
    for room in rng.permutation(layout.rooms):
        room = int(room)
        if rng.random() < egocentric_rate:
            x, y = seen.positions[room]
            model.describe(speaker.egocentric(room), seen.view((x, y, 0.0), room))
            continue
        pose = _stop_in_sight(layout, room, rng)
        view = seen.view(_as_seen(pose, layout, seen))
        model.describe(speaker.allocentric(room, pose), view)
        key = speaker.name_of(room).lower()
        described[key] = room
        trace = [_entropy_of(model, view, key)]
        for _ in range(questions):
            now += seconds_between_questions
            question = model.best_question(view, now)
            if question is not None:
                asked += 1
                model.answer(question.id, speaker.answer(question, pose, HALLWAY_REGION), view)
            trace.append(_entropy_of(model, view, key))
        traces.append(tuple(trace))
    final = layout.view(layout.stops[0])
    stale = fuse(final, layout.labels, model.evidence)
    stale_true = _true_region_probability(model.groundings(seen.view(layout.stops[0])),
                                          described)
    fused = fuse(final, layout.labels, model.reground(final))
    return SessionResult(_accuracy(layout, layout.baseline), _accuracy(layout, stale),
                         _accuracy(layout, fused), stale_true,
                         _true_region_probability(model.groundings(final), described),
                         tuple(traces), asked)


IN_SIGHT = 9.0


def _entropy_of(model: LanguageModel, view: MapView, key: str) -> float:
    """The entropy of the grounding of a referent that was described, hence grounded."""
    entropy = model.groundings(view)[key].entropy
    assert entropy is not None, f"{key!r} was described, so it has a posterior"
    return entropy


def _as_seen(pose: Pose, layout: Layout, seen: Layout) -> Pose:
    """The robot's pose in the drifted map: it drifts with the hallway it stands in."""
    (x0, y0), (x1, y1) = layout.positions[HALLWAY_REGION], seen.positions[HALLWAY_REGION]
    return (pose[0] + x1 - x0, pose[1] + y1 - y0, pose[2])


def _stop_in_sight(layout: Layout, room: int, rng: np.random.Generator) -> Pose:
    x, y = layout.positions[room]
    near = [stop for stop in layout.stops if np.hypot(stop[0] - x, stop[1] - y) < IN_SIGHT]
    return near[int(rng.integers(len(near)))]


def _true_region_probability(groundings: Mapping[str, Grounding], truth: dict[str, int]
                             ) -> float:
    """Mean posterior of the true region over the referents in ``truth`` (0 if ungrounded)."""
    if not truth:
        return 0.0
    located = [groundings[key].posterior for key in truth]
    return float(np.mean([p[truth[key]] if p else 0.0
                          for key, p in zip(truth, located, strict=True)]))


def _accuracy(layout: Layout, distributions: dict[int, dict[str, float]]) -> float:
    hits = [max(distributions[rid], key=distributions[rid].__getitem__) == label
            for rid, label in layout.truth.items()]
    return float(np.mean(hits))

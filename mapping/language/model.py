"""``LanguageModel``: descriptions and answers in, label evidence and questions out.

The model owns everything people said; the map owns regions. Every call takes the
current ``MapView`` and regrounds from scratch: ``describe`` reads a sentence,
``reground`` and ``answer`` return the complete evidence of all that was said (to
replace the map's language counts), ``best_question`` the question worth asking now.
Each described label is weighed against the map's own evidence and its speaker's
reliability (``mapping.language.label_evidence``). A bad sentence, view or answer
raises and leaves the model as it was (docs/design.md §7).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from mapping.language.errors import LanguageError, QuestionError
from mapping.language.grounding import (
    DEFAULT_SPEAKER,
    Anchor,
    Constraint,
    Grounder,
    NoiseModel,
    Referent,
    entropy_bits,
)
from mapping.language.label_evidence import Report, SpeakerReliability, weigh
from mapping.language.lexicon import Lexicon, Reading
from mapping.language.questions import (
    Probe,
    Question,
    QuestionCosts,
    information_gain,
    probes_for,
)
from mapping.language.relations import RelationParameters
from mapping.language.reliability import ReliabilityPrior
from mapping.language.understanding import understand
from mapping.language.view import MapView, fuse
from mapping.language_anchoring import LabelEvidence

DESCRIPTION_WEIGHT = 3.0
"""Pseudo-counts a surely informed description adds to its label: more than a vague
credal prior (IDM strength 2), less than the objects of a place well seen."""


@dataclass(frozen=True)
class Grounding:
    """Where a referent is believed to be: posterior over region ids (None: ungrounded)."""

    key: str
    phrase: str
    label: str | None
    posterior: dict[int, float] | None
    speaker: str = DEFAULT_SPEAKER

    @property
    def entropy(self) -> float | None:
        if self.posterior is None:
            return None
        return entropy_bits(np.array(list(self.posterior.values())))


class LanguageModel:
    """Language evidence and questions for a map labelled with ``labels``."""

    def __init__(
        self,
        labels: Sequence[str],
        *,
        lexicon: Lexicon | None = None,
        relations: RelationParameters | None = None,
        noise: NoiseModel | None = None,
        costs: QuestionCosts | None = None,
        reliability: ReliabilityPrior | None = None,
        description_weight: float = DESCRIPTION_WEIGHT,
    ) -> None:
        if not labels or len(set(labels)) != len(labels):
            raise LanguageError(f"labels must be distinct and non-empty, got {list(labels)}")
        self.labels = tuple(labels)
        self.lexicon = lexicon or Lexicon(self.labels)
        self.relations = relations or RelationParameters()
        self.noise = noise or NoiseModel()
        self.costs = costs or QuestionCosts()
        self.reliability = reliability or ReliabilityPrior()
        self.description_weight = description_weight
        self._referents: dict[str, Referent] = {}
        self._names: dict[str, str] = {}
        self._open_questions: dict[str, tuple[Question, Probe, Anchor]] = {}
        self._asked_about: dict[str, int] = {}
        self._asked: set[tuple[str, str, int]] = set()
        self._last_asked: float | None = None
        self._question_count = 0
        self.evidence: list[LabelEvidence] = []
        """The complete evidence from the last call that grounded."""
        self.speakers: dict[str, SpeakerReliability] = {}
        """Each speaker's reliability, from the last call that grounded."""

    @property
    def names(self) -> frozenset[str]:
        """The names of the places said so far: a name said once is a place later."""
        return frozenset(self._names)

    # -- descriptions ------------------------------------------------------------------
    def describe(
        self, text: str, view: MapView, speaker: str = DEFAULT_SPEAKER
    ) -> list[LabelEvidence]:
        """Read ``text`` (said by ``speaker``) and return all evidence, this
        description's included (a new report changes its speaker's reliability, so the
        weight of what they said before)."""
        view.check_labels(self.labels)
        if not speaker.strip():
            raise LanguageError("a speaker is a non-empty name")
        understood = understand(text, self.lexicon, self._names)
        anchor = Anchor.of(view)
        key = self._referent_for(understood.figure, speaker)
        self._referents[key].constraints.extend(
            Constraint(predicate, anchor) for predicate in understood.predicates)
        self._ground(view)
        return self.evidence

    def reground(self, view: MapView) -> list[LabelEvidence]:
        """All evidence, grounded again on ``view`` (after the map changed)."""
        view.check_labels(self.labels)
        self._ground(view)
        return self.evidence

    def groundings(self, view: MapView) -> dict[str, Grounding]:
        """Each referent's grounding on ``view``, keyed by referent (name or "#n")."""
        view.check_labels(self.labels)
        posteriors, _ = self._ground(view)
        groundings = {}
        for key, referent in self._referents.items():
            posterior = posteriors[key]
            groundings[key] = Grounding(
                key, referent.phrase, referent.label,
                None if posterior is None else dict(zip(view.ids, map(float, posterior),
                                                        strict=True)),
                referent.speaker)
        return groundings

    # -- questions ---------------------------------------------------------------------
    def suggested_question(self, view: MapView, now: float) -> Question | None:
        """The question ``best_question`` would ask at ``now``, without asking it: nothing
        changes, so a reader can show it; asking it next gives it the same id."""
        chosen = self._choose(view, now)
        return None if chosen is None else chosen[0]

    def best_question(self, view: MapView, now: float) -> Question | None:
        """The question with the largest gain minus cost, if it is worth asking (gain and
        score above their minimums).

        Returning a question means the robot asks it: the time and the per-referent count
        that the cost uses are updated.
        """
        chosen = self._choose(view, now)
        if chosen is None:
            return None
        question, probe, anchor = chosen
        self._question_count += 1
        self._open_questions[question.id] = (question, probe, anchor)
        self._asked.add((question.referent, question.text, anchor.region_id))
        self._asked_about[question.referent] = self._asked_about.get(question.referent, 0) + 1
        self._last_asked = now
        return question

    def answer(self, question_id: str, yes: bool, view: MapView) -> list[LabelEvidence]:
        """Fold a yes/no answer into the referent's grounding; return all evidence."""
        if question_id not in self._open_questions:
            raise QuestionError(f"no open question {question_id!r}; open: "
                                f"{sorted(self._open_questions)}")
        if not isinstance(yes, bool):
            raise LanguageError(f"an answer is yes (True) or no (False), got {yes!r}")
        view.check_labels(self.labels)
        question, probe, anchor = self._open_questions.pop(question_id)
        self._referents[question.referent].constraints.append(
            Constraint(probe.predicate, anchor, yes))
        return self.reground(view)

    # -- internals ---------------------------------------------------------------------
    def _choose(self, view: MapView, now: float) -> tuple[Question, Probe, Anchor] | None:
        """The best question at ``now`` (numbered as the next one asked), or None."""
        view.check_labels(self.labels)
        if not math.isfinite(now):
            raise LanguageError(f"now must be a finite time in seconds, got {now!r}")
        anchor = Anchor.of(view)
        scored = list(self._candidates(view, anchor, now))
        if not scored:
            return None
        score, key, probe, gain, cost = max(scored, key=lambda candidate: candidate[0])
        if score < self.costs.minimum_score or gain < self.costs.minimum_gain:
            return None
        predicate = probe.predicate
        landmark = (predicate.landmarks[0].phrase.text if predicate.landmarks else None)
        question = Question(f"q{self._question_count + 1}", probe.text(self._referents[key]),
                            key, predicate.relation, landmark, predicate.target, gain, cost,
                            now)
        return question, probe, anchor

    def _candidates(
        self, view: MapView, anchor: Anchor, now: float
    ) -> Iterator[tuple[float, str, Probe, float, float]]:
        """(score, referent key, probe, gain, cost) of every question that can be asked."""
        posteriors, grounder = self._ground(view)
        named = [other.reading for other in self._referents.values()
                 if other.reading.name is not None]
        for key, referent in self._referents.items():
            posterior = posteriors[key]
            if posterior is None or entropy_bits(posterior) <= 1e-9:
                continue
            cost = self.costs.cost(now, self._last_asked, self._asked_about.get(key, 0))
            landmarks = [reading for reading in named if reading.name != referent.reading.name]
            for probe in probes_for(referent, view, landmarks, self.labels):
                text = probe.text(referent)
                if (key, text, anchor.region_id) in self._asked:
                    continue
                fit = grounder.applicability(probe.predicate, anchor)
                if fit is not None:
                    gain = information_gain(posterior, grounder.answer_likelihood(fit, True))
                    yield gain - cost, key, probe, gain, cost

    def _referent_for(self, reading: Reading, speaker: str) -> str:
        if reading.name is not None and reading.name in self._names:
            return self._names[reading.name]
        key = reading.name if reading.name is not None else f"#{len(self._referents) + 1}"
        self._referents[key] = Referent(key, reading, speaker=speaker)
        if reading.name is not None:
            self._names[reading.name] = key
        return key

    def _grounder(self, view: MapView, label_prior: Mapping[str, np.ndarray]) -> Grounder:
        return Grounder(view, self._referents, self._names, label_prior, self.relations,
                        self.noise)

    def _label_prior(
        self, view: MapView, posteriors: Mapping[str, np.ndarray | None]
    ) -> dict[str, np.ndarray]:
        """P(label | region) per label: the view fused with egocentric evidence only."""
        egocentric, _ = self._weigh(posteriors, view)
        fused = fuse(view, self.labels, egocentric)
        return {label: np.array([fused[rid][label] for rid in view.ids])
                for label in self.labels}

    def _ground(self, view: MapView) -> tuple[dict[str, np.ndarray | None], Grounder]:
        """Every referent's posterior, and the grounder that computed them."""
        plain = {label: column for label, column
                 in zip(self.labels, view.distributions(self.labels).T, strict=True)}
        first = self._grounder(view, plain)
        egocentric = {key: first.posterior(key) for key, referent in self._referents.items()
                      if referent.is_egocentric}
        grounder = self._grounder(view, self._label_prior(view, egocentric))
        posteriors = {key: egocentric[key] if key in egocentric else grounder.posterior(key)
                      for key in self._referents}
        self.evidence, self.speakers = self._weigh(posteriors, view)
        return posteriors, grounder

    def _weigh(
        self, posteriors: Mapping[str, np.ndarray | None], view: MapView
    ) -> tuple[list[LabelEvidence], dict[str, SpeakerReliability]]:
        """The evidence of the labelled, grounded referents among ``posteriors``."""
        reports = []
        for key, posterior in posteriors.items():
            referent = self._referents[key]
            if posterior is not None and referent.label is not None:
                reports.append(Report(referent.speaker, referent.label, posterior))
        return weigh(reports, view.ids, self.labels, view.distributions(self.labels),
                     view.views(), self.reliability, self.description_weight)

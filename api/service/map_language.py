"""What was said to one map: its ``LanguageModel``, the descriptions, the question asked.

``MapLanguage`` keeps the model and the map in step: every change regrounds all that was
said on the map's current view and replaces the map's language pseudo-counts. Asking a
question is a write (logged with its time); reading the question worth asking changes
nothing. ``state()`` keeps the model's inputs (every call that changed it, with its
``MapView``) and ``replayed`` rebuilds the model from them. Why: docs/design.md §7.5-7.6,
§8.4.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from api.service.errors import ApiError, BadRequest, Conflict, ServiceError
from api.service.view_json import view_from_json, view_to_json
from mapping.language import (
    DEFAULT_SPEAKER,
    DescriptionError,
    Grounding,
    LanguageError,
    LanguageModel,
    MapView,
    Question,
    QuestionError,
    SpeakerReliability,
    ViewError,
    parse,
    understand,
    view_of_map,
)
from mapping.topological_map import TopologicalMap
from ontology.errors import InputError

STATE_VERSION = 2
"""Version of ``MapLanguage.state()``; ``replayed`` refuses any other."""


class LanguageStateError(ServiceError, InputError):
    """A language state that cannot be replayed: malformed, another version, or calls the
    model answers differently than recorded. The message says which call and why."""


DescriptionSource = Literal["description", "observation"]
"""POSTed, or an observation's ``label_text``."""


def _source(value: object) -> DescriptionSource:
    if value == "description":
        return "description"
    if value == "observation":
        return "observation"
    raise LanguageStateError(f"unknown description source {value!r}")


@dataclass(frozen=True)
class Description:
    """A sentence the map took, after its first ``after`` observations; ``source`` is
    ``description`` (POSTed) or ``observation`` (an observation's ``label_text``);
    ``speaker`` is who said it."""

    text: str
    after: int
    source: DescriptionSource
    speaker: str = DEFAULT_SPEAKER


def check_readable(text: str) -> None:
    """``BadRequest`` with the column where reading stopped, if the grammar cannot read
    ``text`` (checked before anything else is touched)."""
    try:
        parse(text)
    except DescriptionError as error:
        raise refusal(error) from error


def refusal(error: DescriptionError) -> BadRequest:
    return BadRequest(f"cannot read the description: column {error.column}: {error.reason}",
                      details=[f"column {error.column}", f"text: {error.text}",
                               f"kind: {error.kind}"])


class MapLanguage:
    """The language state of one live map (the caller holds the map's lock)."""

    def __init__(self, labels: tuple[str, ...]) -> None:
        self.model = LanguageModel(labels)
        self.descriptions: list[Description] = []
        self.asked: Question | None = None
        """The last question asked, while it is open and nothing changed since."""
        self._open: set[str] = set()
        self._answered: set[str] = set()
        self._said = 0
        self._calls: list[dict[str, Any]] = []
        """Every model call that changed the model, with its inputs (see ``state``)."""

    # -- what the service calls -------------------------------------------------------
    def check(self, text: str) -> None:
        """``BadRequest`` (with the column and why) if ``text`` is no description this map
        can take, names it learned included; nothing is changed either way."""
        try:
            understand(text, self.model.lexicon, self.model.names)
        except DescriptionError as error:
            raise refusal(error) from error

    def describe(self, topological_map: TopologicalMap, text: str, after: int,
                 source: DescriptionSource = "description",
                 speaker: str = DEFAULT_SPEAKER) -> None:
        """Ground ``text`` on the map and apply the model's complete evidence."""
        self._describe(_view(topological_map), text, after, source, speaker)
        self._changed(topological_map)

    def answer(self, topological_map: TopologicalMap, question_id: str, yes: bool) -> None:
        """Fold a yes/no answer in: 409 for a question already answered, 400 for one never
        asked."""
        if question_id in self._answered:
            raise Conflict(f"question {question_id!r} was already answered")
        self._answer(_view(topological_map), question_id, yes)
        self._changed(topological_map)

    def ask(self, topological_map: TopologicalMap, now: float) -> Question | None:
        """A new best question (the model records that it asked), or None."""
        if topological_map.node_count == 0:
            return None
        return self._ask(_view(topological_map), now)

    def suggest(self, topological_map: TopologicalMap, now: float) -> Question | None:
        """The open question, else the one ``ask`` would ask now; changes nothing."""
        if self.asked is not None or topological_map.node_count == 0:
            return self.asked
        return self.model.suggested_question(_view(topological_map), now)

    def map_changed(self, topological_map: TopologicalMap) -> None:
        """After an observation: reground what was said on the new regions."""
        self.asked = None
        if self._said:
            topological_map.set_language_evidence(self.model.reground(_view(topological_map)))

    def groundings(self, topological_map: TopologicalMap) -> list[Grounding]:
        if topological_map.node_count == 0:
            return []
        return list(self.model.groundings(_view(topological_map)).values())

    def speakers(self) -> list[SpeakerReliability]:
        """Each speaker's reliability as of the last grounding, by name."""
        return [self.model.speakers[name] for name in sorted(self.model.speakers)]

    # -- state -------------------------------------------------------------------------
    def state(self) -> dict[str, Any]:
        """The model's inputs so far and the open question, as plain JSON types."""
        return {"version": STATE_VERSION, "calls": list(self._calls),
                "asked": None if self.asked is None else self.asked.id}

    @classmethod
    def replayed(cls, labels: tuple[str, ...], state: dict[str, Any]) -> MapLanguage:
        """The language ``state()`` described, rebuilt by calling a new model with the same
        inputs; LanguageStateError if it cannot be (the map is not touched either way)."""
        if not isinstance(state, dict) or state.get("version") != STATE_VERSION:
            raise LanguageStateError(f"language state version must be {STATE_VERSION}")
        language = cls(labels)
        asked: dict[str, Question] = {}
        calls = state.get("calls")
        if not isinstance(calls, list):
            raise LanguageStateError("language state: 'calls' must be a list")
        for i, call in enumerate(calls):
            try:
                question = language._replay_call(call)
            except (KeyError, TypeError, ValueError, ApiError) as error:
                # ValueError: a field int() or float() cannot read, or the model's
                # LanguageError (the view's ViewError among them)
                raise LanguageStateError(f"language state call {i}: {type(error).__name__}: "
                                         f"{error}") from error
            if question is not None:
                asked[question.id] = question
        open_id = state.get("asked")
        if open_id is not None and (open_id not in asked or open_id not in language._open):
            raise LanguageStateError(f"language state: the open question {open_id!r} was "
                                     "never asked or is answered")
        language.asked = None if open_id is None else asked[open_id]
        return language

    def _replay_call(self, call: dict[str, Any]) -> Question | None:
        view = view_from_json(call["view"])
        if call["call"] == "describe":
            self._describe(view, str(call["text"]), int(call["after"]), _source(call["source"]),
                           str(call["speaker"]))
        elif call["call"] == "answer":
            self._answer(view, str(call["question_id"]), bool(call["yes"]))
        elif call["call"] == "ask":
            question = self._ask(view, float(call["now"]))
            if question is None or question.id != call["question"]:
                raise LanguageStateError(f"the model asked {question and question.id} "
                                         f"instead of question {call['question']!r}")
            return question
        else:
            raise LanguageStateError(f"unknown call {call['call']!r}")
        return None

    # -- model calls, on a view ----------------------------------------------------------
    def _describe(self, view: MapView, text: str, after: int, source: DescriptionSource,
                  speaker: str) -> None:
        try:
            self.model.describe(text, view, speaker)
        except DescriptionError as error:
            raise refusal(error) from error
        except LanguageError as error:
            raise BadRequest(f"cannot take the description: {error}") from error
        self.descriptions.append(Description(text, after, source, speaker))
        self._record({"call": "describe", "text": text, "after": after, "source": source,
                      "speaker": speaker}, view)

    def _answer(self, view: MapView, question_id: str, yes: bool) -> None:
        try:
            self.model.answer(question_id, yes, view)
        except QuestionError as error:
            raise BadRequest(f"there is no open question {question_id!r}; open: "
                             f"{sorted(self._open)}") from error
        self._open.discard(question_id)
        self._answered.add(question_id)
        self._record({"call": "answer", "question_id": question_id, "yes": yes}, view)

    def _ask(self, view: MapView, now: float) -> Question | None:
        question = self.model.best_question(view, now)
        if question is not None:
            self._open.add(question.id)
            self._calls.append({"call": "ask", "now": now, "question": question.id,
                                "view": view_to_json(view)})
        self.asked = question
        return question

    def _record(self, call: dict[str, Any], view: MapView) -> None:
        """Remember a call that changed what was said (a description or an answer)."""
        self._calls.append(call | {"view": view_to_json(view)})
        self._said += 1
        self.asked = None

    def _changed(self, topological_map: TopologicalMap) -> None:
        topological_map.set_language_evidence(self.model.evidence)


def _view(topological_map: TopologicalMap) -> MapView:
    try:
        return view_of_map(topological_map)
    except ViewError as error:
        raise Conflict(f"nothing can be said about this map yet: {error}") from error

"""``/maps/{id}/descriptions``, ``/question``, ``/answers``: language over the API.

People describe places ("the office is down the hall") and answer the yes/no questions
the map asks (asking is a write, like answering); each is grounded on the map's regions,
changes their label distributions and is logged, so a restart replays it at the same point
of the observation sequence.
"""

from __future__ import annotations

from fastapi import APIRouter, Depends

from api.service.live_maps import LiveMap
from api.service.map_language import Description
from api.service.services import Services
from api.web.deps import MapId, ReadableMap, ServicesDep, require_writer
from api.web.errors import JSON_BODY_ERRORS, READ_ERRORS, WRITE_ERRORS, errors
from api.web.map_views import regions_view
from api.web.models import (
    AnswerIn,
    DescriptionIn,
    DescriptionOut,
    GroundingOut,
    LanguageOut,
    QuestionOut,
    SpeakerOut,
)
from api.web.routing import TokenFirstRoute
from mapping.language import Grounding, Question

router = APIRouter(prefix="/maps", tags=["language"], route_class=TokenFirstRoute)
LANGUAGE_WRITE_ERRORS = {**errors(400, 404, 409), **WRITE_ERRORS}
LANGUAGE_BODY_ERRORS = {**LANGUAGE_WRITE_ERRORS, **JSON_BODY_ERRORS}


def _description_out(description: Description) -> DescriptionOut:
    return DescriptionOut(text=description.text, after=description.after,
                          source=description.source, speaker=description.speaker)


def _grounding_out(grounding: Grounding) -> GroundingOut:
    return GroundingOut(referent=grounding.key, phrase=grounding.phrase, label=grounding.label,
                        regions=grounding.posterior, entropy=grounding.entropy,
                        speaker=grounding.speaker)


def _language_out(live: LiveMap, services: Services) -> LanguageOut:
    with live.lock:
        said = live.said()
        return LanguageOut(
            descriptions=[_description_out(d) for d in said.descriptions],
            groundings=[_grounding_out(g) for g in said.groundings(live.ready())],
            speakers=[SpeakerOut(speaker=s.speaker, reliability=s.reliability,
                                 reports=s.reports) for s in said.speakers()],
            regions=regions_view(live.view(), services.classifier),
        )


@router.post("/{map_id:map_id}/descriptions", status_code=201, response_model=LanguageOut,
             dependencies=[Depends(require_writer)],
             responses=LANGUAGE_BODY_ERRORS)
def describe(map_id: MapId, body: DescriptionIn, services: ServicesDep) -> LanguageOut:
    """Ground a description on the map's regions ("this is the office", "okay, the
    classroom is down the hall on the left"); 400 with the column where reading stopped
    and why (not a place, another floor, a question, ...), and nothing stored, for a
    sentence that describes no place the map can hold."""
    services.maps.describe(map_id, body.text, body.speaker)
    return _language_out(services.maps.get(map_id), services)


@router.get("/{map_id:map_id}/descriptions", response_model=LanguageOut, responses=READ_ERRORS)
def descriptions(live: ReadableMap, services: ServicesDep) -> LanguageOut:
    """What was said to the map, where each place spoken of is believed to be, and the
    regions' label distributions."""
    return _language_out(live, services)


def _question_out(question: Question | None, asked: bool) -> QuestionOut | None:
    if question is None:
        return None
    return QuestionOut(id=question.id, text=question.text, referent=question.referent,
                       gain=question.gain, cost=question.cost, asked=asked)


@router.get("/{map_id:map_id}/question", response_model=QuestionOut | None, responses=READ_ERRORS)
def question(live: ReadableMap, services: ServicesDep) -> QuestionOut | None:
    """The yes/no question worth asking now, or null; reading it changes nothing. It is
    the open question if the map asked one and nothing changed since (``asked`` true),
    else the one that asking now would ask."""
    return _question_out(*services.maps.suggested_question(live.record.id))


@router.post("/{map_id:map_id}/question", response_model=QuestionOut | None,
             dependencies=[Depends(require_writer)], responses=LANGUAGE_WRITE_ERRORS)
def ask(map_id: MapId, services: ServicesDep) -> QuestionOut | None:
    """Ask the question worth asking now (logged, as an answer is: the cost of bothering
    the person depends on when and how often the map asked), or null when none is worth
    it. The same question comes back until it is answered or the map changes."""
    return _question_out(services.maps.ask(map_id), asked=True)


@router.post("/{map_id:map_id}/answers", status_code=201, response_model=LanguageOut,
             dependencies=[Depends(require_writer)], responses=LANGUAGE_BODY_ERRORS)
def answer(map_id: MapId, body: AnswerIn, services: ServicesDep) -> LanguageOut:
    """Answer a question: 400 if it was never asked, 409 if it was already answered."""
    services.maps.answer(map_id, body.question_id, body.yes)
    return _language_out(services.maps.get(map_id), services)

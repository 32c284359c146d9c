"""``GET /``: the web page (static HTML + JS, no build step) that draws a map live.

The page's examples (the query box's default, the description box's hint) name the first
region label of the ontology in force, so a page served under any ontology speaks of its
places ("P(Kitchen | region 0)" under the home ontology).
"""

from __future__ import annotations

import html
from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import HTMLResponse

from api.web.deps import ServicesDep
from credal.labels import region_labels
from mapping.language import Lexicon
from ontology.model import Ontology

router = APIRouter(include_in_schema=False)
INDEX = Path(__file__).resolve().parent.parent / "page.html"
"""The page with its example markers; kept out of ``/static`` so that it is only ever
served filled in."""


@router.get("/")
def index(services: ServicesDep) -> HTMLResponse:
    page = INDEX.read_text(encoding="utf-8")
    for marker, text in examples(services.knowledge.current.ontology).items():
        page = page.replace("{{" + marker + "}}", html.escape(text))
    return HTMLResponse(page)


def examples(ontology: Ontology) -> dict[str, str]:
    """The page's example query and description for ``ontology``'s first region label."""
    labels = tuple(region_labels(ontology))
    word = Lexicon(labels).words_for(labels[0])[0]
    return {"query": f"P({labels[0]} | region 0)", "description": f"the {word} is down the hall"}

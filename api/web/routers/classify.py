"""``POST /classify``: interval probabilities of the place concepts given what was seen,
as counts, as detections, or as an image run through SIFT template detection."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, File, Form, UploadFile

from api.service.classifier import Evidence, counts_of
from api.service.errors import BadRequest
from api.service.limits import MAX_TEMPLATES
from api.service.services import Services
from api.web.bodies import evidence_of
from api.web.deps import ServicesDep
from api.web.errors import JSON_BODY_ERRORS, errors
from api.web.models import ClassificationOut, IntervalOut, ObjectsIn
from api.web.routing import TokenFirstRoute

router = APIRouter(prefix="/classify", tags=["classification"], route_class=TokenFirstRoute)


def classification_out(services: Services, evidence: Evidence) -> ClassificationOut:
    version = services.knowledge.current.version
    result = services.classifier.classify(evidence, version)
    return ClassificationOut(
        engine=result.engine,
        converged=result.converged,
        sweeps=result.sweeps,
        change=result.change,
        ontology_version=version,
        objects=counts_of(evidence),
        intervals={c: IntervalOut(lower=lo, upper=hi) for c, (lo, hi) in result.intervals.items()},
    )


@router.post("", response_model=ClassificationOut, responses=JSON_BODY_ERRORS)
def classify_objects(body: ObjectsIn, services: ServicesDep) -> ClassificationOut:
    """Classify a place from object counts (``{"objects": {"Chair": 2}}``) or from a list
    of detections with optional likelihood-ratio intervals (soft evidence)."""
    return classification_out(services, evidence_of(body))


@router.post("/image", response_model=ClassificationOut, responses=errors(400, 413, 422))
def classify_image(
    services: ServicesDep,
    image: Annotated[UploadFile, File(description="the camera frame (PNG, JPEG, ...)")],
    # Plain lists, not optional ones: the schema of a list of files is then one a client
    # (or a fuzzer) sends as files.
    templates: Annotated[list[UploadFile], File(
        default_factory=list,
        description="template images to detect, instead of the service's library")],
    template_concepts: Annotated[list[str], Form(
        default_factory=list,
        description="the concept of each uploaded template, in the same order")],
) -> ClassificationOut:
    """Detect objects in an image (SIFT templates; confident detections are hard
    evidence, doubtful ones soft) and classify the place they are in."""
    uploads, concepts = templates, template_concepts
    if len(uploads) != len(concepts):
        raise BadRequest(f"{len(uploads)} templates but {len(concepts)} template_concepts: "
                         "give one concept per template")
    if len(uploads) > MAX_TEMPLATES:
        raise BadRequest(f"{len(uploads)} templates: at most {MAX_TEMPLATES} per request")
    if uploads:
        library = services.vision.uploaded_library(
            [(c, u.file.read()) for c, u in zip(concepts, uploads, strict=True)])
    else:
        library = services.vision.service_library()
    return classification_out(services, services.vision.detect(library, image.file.read()))

"""Every limit on what a request may ask of the service: each value, and why it is that.

Three kinds, for three reasons (docs/design.md §8.7):

- the language's: how deep and how large one concept expression may be. They are rules of
  the CRALC language (``ontology.text``), the same for a file, ``PUT /ontology`` and a
  query, so that an expression one accepts the others accept too;
- the contract's: bounds published in the OpenAPI schema (counts, lengths, ranges). They
  are the same on every server, so that a client can rely on them;
- the budget's (``Limits``): what one request may cost this server (bytes, pixels,
  grounded nodes, requests per address). Defaults here; a server's settings override them
  (``credalmap serve --limit NAME=VALUE``).

A refusal names the limit and its value, and comes before the work it would bound.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from credal.grounding import MAX_GROUNDING_DEPTH, GroundingCost
from ontology import MAX_CONCEPT_DEPTH, MAX_CONCEPT_SIZE
from perception.limits import DEFAULT_MAX_PIXELS

__all__ = [
    # the language's, defined with the grammar and the compiler
    "MAX_CONCEPT_DEPTH", "MAX_CONCEPT_SIZE", "MAX_GROUNDING_DEPTH",
    # the contract's
    "MAX_ANGLE", "MAX_BATCH", "MAX_DETECTIONS", "MAX_DISTANCE", "MAX_INDEX_DIGITS", "MAX_LABELS",
    "MAX_LIKELIHOOD", "MAX_OBJECT_COUNT", "MAX_POSE_INDEX", "MAX_QUERY_LENGTH",
    "MAX_QUESTION_ID", "MAX_RELATIVE", "MAX_SEED", "MAX_SIGMA", "MAX_TEMPLATES", "MAX_TEXT",
    "MAX_TIMESTAMP", "MIN_SIGMA",
    # the budget's
    "Limits",
]

# -- the contract's --------------------------------------------------------------------
#: Count of one object label in an observation, a classification or a query's
#: ``objects``: grounding lifts equal objects into one class, but the evidence is still
#: built per object; no room holds a thousand of one thing a robot tells apart.
MAX_OBJECT_COUNT = 1000
#: Labels in one ``objects``: more than any ontology's detector has.
MAX_LABELS = 64
#: Detections in one request: each may carry its own likelihood, and the grounding
#: budget below bounds how many distinct ones can be grounded together.
MAX_DETECTIONS = 1000
#: Relative pose measurements in one observation (loop-closure candidates of one stop).
MAX_RELATIVE = 16
#: Observations in one batch (``POST /maps/{id}/observations/batch``): a backlog of
#: minutes of stops; the map's lock is held for the whole batch, so a writer of another
#: batch waits at most about a second (100 steps of 5-10 ms).
MAX_BATCH = 100
#: Characters of a description, a ``label_text`` and a question id: a sentence, a name.
MAX_TEXT = 500
MAX_QUESTION_ID = 64
#: Characters of a query: a long concept expression fits; a generated one does not.
MAX_QUERY_LENGTH = 2000
#: Digits of a region or pose number in a query (no map has a billion poses).
MAX_INDEX_DIGITS = 9
#: Templates uploaded with one ``POST /classify/image``: each is matched against the image.
MAX_TEMPLATES = 64
#: Odometry and relative poses: metres and radians. Beyond 10 km or 10 rad a reading is
#: a unit error, and the pose solver's conditioning suffers long before.
MAX_DISTANCE = 1e4
MAX_ANGLE = 10.0
#: Standard deviations of a relative measurement (from a tenth of a millimetre to a km).
MIN_SIGMA, MAX_SIGMA = 1e-4, 1e3
#: Likelihood ratio bounds of a detection; larger is certainty, which ``objects`` says.
MAX_LIKELIHOOD = 1e9
#: Observation timestamps, seconds (year 33658: any clock's epoch fits).
MAX_TIMESTAMP = 1e12
#: A map's random seed and a relative measurement's target pose.
MAX_SEED = 2**31 - 1
MAX_POSE_INDEX = 10**9


# -- the budget's ----------------------------------------------------------------------
@dataclass(frozen=True)
class Limits:
    """What one request may cost this server; every field can be set at start-up."""

    #: JSON and text bodies, on every route but the uploads: 413 before a byte is parsed.
    #: An ontology or an observation is kilobytes.
    max_body_bytes: int = 1 << 20
    #: Bodies of the multipart upload routes (``POST /classify/image``,
    #: ``POST /maps/{id}/observations/image``): camera frames and template libraries.
    max_upload_bytes: int = 16 << 20
    #: One uploaded image; a larger one is refused with 413.
    max_image_bytes: int = 8 << 20
    #: Width x height of a decoded image: a small file can still be a huge bitmap.
    max_pixels: int = DEFAULT_MAX_PIXELS
    #: Grounded nodes one classification or query may need, as bounded before compiling
    #: (``credal.grounding.cost``): ordinary places and queries bound at a few thousand,
    #: and the CPU time per bounded node (``python -m benchmarks limits``) keeps the
    #: costliest accepted request under a second.
    max_grounding_nodes: int = 10_000
    #: Requests per minute per client address on the routes that need no token (reads,
    #: queries, classification); a caller with the write token is not counted. None: off.
    max_requests_per_minute: int | None = None

    def __post_init__(self) -> None:
        for spec in dataclasses.fields(self):
            value = getattr(self, spec.name)
            if value is not None and (isinstance(value, bool) or value <= 0):
                raise ValueError(f"limit {spec.name} must be a positive number, got {value!r}")

    @classmethod
    def names(cls) -> tuple[str, ...]:
        return tuple(spec.name for spec in dataclasses.fields(cls))

    def overridden(self, assignments: list[str]) -> Limits:
        """These limits with ``NAME=VALUE`` assignments applied (``none`` turns an
        optional one off); ``ValueError`` naming a bad one."""
        changes: dict[str, Any] = {}
        for assignment in assignments:
            name, equals, text = assignment.partition("=")
            name = name.strip()
            if not equals or name not in self.names():
                raise ValueError(f"{assignment!r}: expected NAME=VALUE with NAME one of "
                                 f"{', '.join(self.names())}")
            try:
                changes[name] = None if text.strip().lower() == "none" else int(text)
            except ValueError:
                raise ValueError(f"{assignment!r}: the value must be an integer") from None
        return dataclasses.replace(self, **changes)

    def grounding_refusal(self, cost: GroundingCost, what: str) -> str | None:
        """Why grounding ``what`` is refused, or None when it fits the budget."""
        if cost.nodes <= self.max_grounding_nodes:
            return None
        return (f"{what} would ground up to {cost.nodes} network nodes, over the limit "
                f"max_grounding_nodes={self.max_grounding_nodes}: ask about fewer kinds of "
                "objects (detections with equal label and likelihood count once) or a "
                "smaller concept expression")

"""The JSON contract of the REST service (pydantic models, published in the OpenAPI schema).

Limits live in the types (lengths, ranges, patterns), so a request that breaks one is
refused with 422 before any handler runs and before anything is written.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, StringConstraints, model_validator

from api.service.query import MAP_ID_PATTERN

#: Largest count of one object label in a request: bounds the work one request causes.
MAX_OBJECT_COUNT = 1000
MAX_LABELS = 64

MapId = Annotated[str, StringConstraints(pattern=MAP_ID_PATTERN)]
Label = Annotated[str, StringConstraints(pattern=r"^[A-Za-z_][A-Za-z0-9_]{0,63}$")]
Count = Annotated[int, Field(ge=0, le=MAX_OBJECT_COUNT)]
Probability = Annotated[float, Field(ge=0.0, le=1.0)]
Distance = Annotated[float, Field(ge=-1e4, le=1e4, allow_inf_nan=False)]
Angle = Annotated[float, Field(ge=-10.0, le=10.0, allow_inf_nan=False)]
LikelihoodRatio = Annotated[float, Field(ge=0.0, le=1e9, allow_inf_nan=False)]


class Strict(BaseModel):
    """Unknown fields are an error: a misspelt field must not be silently ignored."""

    model_config = ConfigDict(extra="forbid")


class ErrorOut(BaseModel):
    error: str
    details: list[str] = []
    error_id: str | None = Field(
        default=None, description="a 500's id, also in the server's log line of the error")
    moved_to: list[int] | None = Field(
        default=None,
        description="a 410's: the regions that now hold the poses of the region asked about "
                    "(it was merged into another, or a revision of the latest poses moved "
                    "them); ask again with one of these ids")


class Health(BaseModel):
    status: Literal["ok"]
    ontology_version: int
    maps: int
    ontology_file_error: str | None = Field(
        description="why the last edit of the ontology file was rejected, if it was"
    )


# -- ontology ------------------------------------------------------------------
class OntologyVersionOut(BaseModel):
    version: int
    source: str = Field(description="bundled, request or file")
    created: str
    current: bool


# -- classification --------------------------------------------------------------
class Detection(Strict):
    """One detected object; ``likelihood`` bounds P(seen | is label) / P(seen | is not)."""

    label: Label
    likelihood: tuple[LikelihoodRatio, LikelihoodRatio] | None = None

    @model_validator(mode="after")
    def _ordered(self) -> Detection:
        if self.likelihood is not None and self.likelihood[0] > self.likelihood[1]:
            raise ValueError("likelihood must be [lower, upper] with lower <= upper")
        return self


Counts = Annotated[dict[Label, Count], Field(max_length=MAX_LABELS)]
Detections = Annotated[list[Detection], Field(max_length=MAX_OBJECT_COUNT)]


class ObjectsIn(Strict):
    """What was seen: counts per label, or a list of detections (not both)."""

    objects: Counts | None = Field(None, examples=[{"Chair": 2, "Table": 1}])
    detections: Detections | None = None

    @model_validator(mode="after")
    def _one_kind(self) -> ObjectsIn:
        if self.objects is not None and self.detections is not None:
            raise ValueError("give either 'objects' (counts) or 'detections', not both")
        return self


class IntervalOut(BaseModel):
    lower: Probability
    upper: Probability


class ClassificationOut(BaseModel):
    engine: str
    converged: bool
    sweeps: int
    change: float
    ontology_version: int
    objects: dict[str, int]
    intervals: dict[str, IntervalOut]


# -- maps ----------------------------------------------------------------------
class MapCreateIn(Strict):
    id: MapId
    private: bool = Field(False, description="readable only with the read token returned now")
    seed: Annotated[int, Field(ge=0, le=2**31 - 1)] = 0


class MapOut(BaseModel):
    id: str
    created: str
    private: bool
    observations: int


class MapCreatedOut(MapOut):
    read_token: str | None = Field(description="only for private maps; shown only once")


class Pose2D(Strict):
    """A planar pose: metres and radians."""

    x: Distance
    y: Distance
    theta: Angle


Sigma = Annotated[float, Field(ge=1e-4, le=1e3, allow_inf_nan=False)]


class Sigmas(Strict):
    x: Sigma = 0.1
    y: Sigma = 0.1
    theta: Sigma = 0.05


class RelativeMeasurementIn(Strict):
    """This pose measured in the frame of an older pose ``target`` (scan/image matching)."""

    target: Annotated[int, Field(ge=0, le=10**9)]
    pose: Pose2D
    sigmas: Sigmas = Sigmas()


class ObservationIn(ObjectsIn):
    """One stop of the robot: where odometry says it is, and what it saw there (counts,
    or detections whose likelihoods reach the region's classification)."""

    odometry: Pose2D = Field(description="absolute odometry reading (as nav_msgs/Odometry)")
    relative: Annotated[list[RelativeMeasurementIn], Field(max_length=16)] = []
    timestamp: Annotated[float, Field(ge=0, le=1e12, allow_inf_nan=False)] | None = Field(
        None, description="seconds; the observation index when absent"
    )
    label_text: Annotated[str, StringConstraints(max_length=500)] | None = Field(
        None, description="egocentric language such as 'this is the kitchen' (stored)"
    )


class ObservationOut(BaseModel):
    map: str
    pose: int = Field(description="index of the pose this observation added")
    observations: int
    region: int | None


class RegionOut(BaseModel):
    id: int
    poses: list[int]
    objects: dict[str, int]
    label: str | None = Field(
        description="the most probable label of the posterior; 'unknown' when no label is "
                    "more probable than every other (a region whose poses saw nothing, "
                    "or an exact tie)")
    labels: dict[str, float] = Field(
        description="the posterior: the region's label distribution over the map's "
                    "labels, which exclude each other and sum to one. It combines the "
                    "credal classification of the region's objects with every pose's "
                    "evidence (and what people said), so it may lie outside the "
                    "intervals")
    intervals: dict[str, IntervalOut] = Field(
        description="per label, the credal classification of the region's objects as "
                    "one place: bounds of P(label | objects) over the ontology's credal "
                    "set, objects seen at few of its poses as soft evidence. Bounds of "
                    "one label, not a distribution: they need not sum to one, and lower "
                    "bounds are often 0 (the ontology does not say the objects are inside "
                    "the place)")


class PoseOut(BaseModel):
    index: int
    x: float
    y: float
    theta: float
    region: int | None


class MapStateOut(MapOut):
    poses: list[PoseOut]
    edges: list[tuple[int, int]]
    regions: list[RegionOut]


# -- queries -------------------------------------------------------------------
class QueryOut(BaseModel):
    query: str
    concept: str
    lower: Probability = Field(
        description="lower bound of P(concept | evidence) over the ontology's credal set; "
                    "for a region or pose, the evidence is the region's objects as one "
                    "place (objects seen at few of its poses soft)")
    upper: Probability = Field(description="upper bound of the same probability")
    map: str | None
    region: int | None
    pose: int | None
    objects: dict[str, int]
    posterior: float | None = Field(
        description="for a concept that is one of the map's labels: the map's posterior "
                    "probability of it for the region, from its label distribution over "
                    "mutually exclusive labels (the interval's classification combined "
                    "with every pose's evidence), so it may lie outside [lower, upper]"
    )
    converged: bool
    engine: str
    ontology_version: int


# -- language ------------------------------------------------------------------
class DescriptionIn(Strict):
    text: Annotated[str, StringConstraints(min_length=1, max_length=500)] = Field(
        examples=["the office is down the hall"])


class DescriptionOut(BaseModel):
    text: str
    after: int = Field(description="how many observations the map had when it was said")
    source: Literal["description", "observation"] = Field(
        description="POSTed, or an observation's label_text")


class QuestionOut(BaseModel):
    id: str
    text: str = Field(examples=["Is the office in front of me?"])
    referent: str = Field(description="what the question is about (a name or '#n')")
    gain: float = Field(description="expected entropy reduction of its grounding, bits")
    cost: float = Field(description="the cost of bothering the person, bits")
    asked: bool = Field(description="whether the map asked it (POST /maps/{id}/question); "
                        "only an asked question can be answered")


class AnswerIn(Strict):
    question_id: Annotated[str, StringConstraints(min_length=1, max_length=64)]
    yes: bool


class GroundingOut(BaseModel):
    referent: str
    phrase: str
    label: str | None = Field(description="the map label the phrase names, if any")
    regions: dict[int, float] | None = Field(
        description="where the referent is believed to be: P(region); null if ungrounded")
    entropy: float | None = Field(description="of that distribution, bits")


class LanguageOut(BaseModel):
    """What was said to a map, where it is believed to be, and the question to ask."""

    descriptions: list[DescriptionOut]
    groundings: list[GroundingOut]
    regions: list[RegionOut] = Field(description="the map's regions after it was applied")

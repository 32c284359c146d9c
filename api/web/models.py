"""The JSON contract of the REST service (pydantic models, published in the OpenAPI schema).

Limits live in the types (lengths, ranges, patterns; values from ``api.service.limits``),
so a request that breaks one is refused with 422 before any handler runs and before
anything is written. Numbers and booleans are strict: ``"x": true`` or ``"x": "1.0"`` is
a client's bug to report, not a number to guess.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    StringConstraints,
    Tag,
    model_validator,
)
from pydantic.fields import FieldInfo

from api.service.limits import (
    MAX_ANGLE,
    MAX_BATCH,
    MAX_DETECTIONS,
    MAX_DISTANCE,
    MAX_LABELS,
    MAX_LIKELIHOOD,
    MAX_OBJECT_COUNT,
    MAX_POSE_INDEX,
    MAX_QUESTION_ID,
    MAX_RELATIVE,
    MAX_SEED,
    MAX_SIGMA,
    MAX_TEXT,
    MAX_TIMESTAMP,
    MIN_SIGMA,
)
from api.service.query import MAP_ID_PATTERN


def _real(low: float, high: float) -> FieldInfo:
    """A finite JSON number in [low, high]; an integer literal is a number too."""
    return Field(ge=low, le=high, allow_inf_nan=False, strict=True)


def _json_integer(value: object) -> object:
    """JSON Schema's integer: any number without a fraction (``3`` or ``3.0``), never a
    boolean or a string."""
    if isinstance(value, bool | str):
        raise ValueError("must be a JSON integer, not a boolean or a string")
    return value


def _integer(low: int, high: int) -> tuple[FieldInfo, BeforeValidator]:
    """The metadata of a JSON integer in [low, high] (the bounds stay in the schema)."""
    return Field(ge=low, le=high), BeforeValidator(_json_integer)


MapId = Annotated[str, StringConstraints(pattern=MAP_ID_PATTERN)]
Label = Annotated[str, StringConstraints(pattern=r"^[A-Za-z_][A-Za-z0-9_]{0,63}$")]
Count = Annotated[int, *_integer(0, MAX_OBJECT_COUNT)]
Probability = Annotated[float, Field(ge=0.0, le=1.0)]
Distance = Annotated[float, _real(-MAX_DISTANCE, MAX_DISTANCE)]
Angle = Annotated[float, _real(-MAX_ANGLE, MAX_ANGLE)]
LikelihoodRatio = Annotated[float, _real(0.0, MAX_LIKELIHOOD)]
Flag = Annotated[bool, Field(strict=True)]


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


class DamageOut(BaseModel):
    detected: str = Field(description="when a start found it")
    kind: str = Field(description="integrity, gap, lost tail, lost map or record")
    map_id: str | None
    lost_observations: int = Field(description="acknowledged observations missing")
    lost_language_events: int = Field(description="acknowledged language events missing")
    message: str


class MisfitOut(BaseModel):
    map: str
    missing: list[str] = Field(description="region labels and objects the map uses that "
                                           "the ontology lacks")


class Health(BaseModel):
    status: Literal["ok"]
    ontology_version: int
    maps: int = Field(description="the maps the caller can list: private ones only with the "
                                  "write token")
    ontology_file_error: str | None = Field(
        description="why the last edit of the ontology file was rejected, if it was"
    )
    damage: list[DamageOut] | None = Field(
        default=None,
        description="damage found in the store at starts, oldest first (write token only; "
                    "null without it)")
    maps_not_fitting: list[MisfitOut] | None = Field(
        default=None,
        description="the maps the ontology in force lacks concepts of (after a forced "
                    "swap; they answer 409): shown to the write token's holder only")
    ontology_file_misfits: list[MisfitOut] | None = Field(
        default=None,
        description="the maps a rejected edit of the ontology file would not have fitted: "
                    "shown to the write token's holder only")


# -- ontology ------------------------------------------------------------------
class OntologyVersionOut(BaseModel):
    version: int
    source: str = Field(description="bundled, request, file or restore")
    created: str
    current: bool


# -- classification --------------------------------------------------------------
class Detection(Strict):
    """One detected object; ``likelihood`` bounds P(seen | is label) / P(seen | is not),
    lower first (a 400 otherwise: an order the schema cannot state)."""

    label: Label
    likelihood: tuple[LikelihoodRatio, LikelihoodRatio] | None = None


# Keys are labels: the schema says so with patternProperties, and nothing else is allowed.
Counts = Annotated[dict[Label, Count],
                   Field(max_length=MAX_LABELS, json_schema_extra={"additionalProperties": False})]
Detections = Annotated[list[Detection], Field(max_length=MAX_DETECTIONS)]


class ObjectsIn(Strict):
    """What was seen: counts per label, or a list of detections (not both; neither is
    nothing seen)."""

    # The rule below, in the schema: not an object of counts and a list of detections.
    model_config = ConfigDict(json_schema_extra={"not": {
        "required": ["objects", "detections"],
        "properties": {"objects": {"type": "object"}, "detections": {"type": "array"}},
    }})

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
    private: Flag = Field(False, description="readable only with the read token returned now")
    seed: Annotated[int, *_integer(0, MAX_SEED)] = 0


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


def _pose_form(value: object) -> str:
    """Which form a pose was sent in, so that a refusal speaks of that form only."""
    return "object" if isinstance(value, dict | Pose2D) else "list"


#: A pose as an object or as the list ``[x, y, theta]`` that recorded datasets use.
PoseIn = Annotated[
    Annotated[Pose2D, Tag("object")] | Annotated[tuple[Distance, Distance, Angle], Tag("list")],
    Discriminator(_pose_form),
    Field(description="{x, y, theta} or [x, y, theta]: metres and radians"),
]
Sigma = Annotated[float, _real(MIN_SIGMA, MAX_SIGMA)]


class Sigmas(Strict):
    x: Sigma = 0.1
    y: Sigma = 0.1
    theta: Sigma = 0.05


class RelativeMeasurementIn(Strict):
    """This pose measured in the frame of an older pose ``target`` (scan/image matching)."""

    target: Annotated[int, *_integer(0, MAX_POSE_INDEX)]
    pose: PoseIn
    sigmas: Sigmas = Sigmas()


class ObservationIn(ObjectsIn):
    """One stop of the robot: where odometry says it is, and what it saw there (counts,
    or detections whose likelihoods reach the region's classification)."""

    odometry: PoseIn = Field(description="absolute odometry reading (as nav_msgs/Odometry): "
                             "{x, y, theta} or [x, y, theta]")
    relative: Annotated[list[RelativeMeasurementIn], Field(max_length=MAX_RELATIVE)] = []
    timestamp: Annotated[float, _real(0, MAX_TIMESTAMP)] | None = Field(
        None, description="seconds; the observation index when absent"
    )
    label_text: Annotated[str, StringConstraints(max_length=MAX_TEXT)] | None = Field(
        None, description="egocentric language such as 'this is the kitchen' (stored)"
    )


class ObservationOut(BaseModel):
    map: str
    pose: int = Field(description="index of the pose this observation added")
    observations: int
    region: int | None


class ObservationBatchIn(BaseModel):
    """Observations in the order the robot made them, applied as if posted one by one."""

    observations: Annotated[list[ObservationIn], Field(min_length=1, max_length=MAX_BATCH)]


class ObservationBatchOut(BaseModel):
    map: str
    observations: int = Field(description="the map's observations after the batch")
    accepted: list[ObservationOut] = Field(description="one per observation, in order")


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
SpeakerName = Annotated[str, StringConstraints(min_length=1, max_length=64,
                                               pattern=r"^[\w .'-]+$")]


class DescriptionIn(Strict):
    text: Annotated[str, StringConstraints(min_length=1, max_length=MAX_TEXT)] = Field(
        examples=["okay, so the office is down the hall on the left"])
    speaker: SpeakerName = Field(
        default="guide", description="who said it: each speaker's reliability is learned "
        "from how well their descriptions agree with what the map's objects show")


class DescriptionOut(BaseModel):
    text: str
    after: int = Field(description="how many observations the map had when it was said")
    source: Literal["description", "observation"] = Field(
        description="POSTed, or an observation's label_text")
    speaker: str


class SpeakerOut(BaseModel):
    speaker: str
    reliability: float = Field(description="the chance that what this speaker says of a "
                               "place's label is informed (mean of its posterior)")
    reports: int = Field(description="how many of their descriptions name a label")


class QuestionOut(BaseModel):
    id: str
    text: str = Field(examples=["Is the room on my left the kitchen?"])
    referent: str = Field(description="what the question is about (a name or '#n')")
    gain: float = Field(description="expected entropy reduction of its grounding, bits")
    cost: float = Field(description="the cost of bothering the person, bits")
    asked: bool = Field(description="whether the map asked it (POST /maps/{id}/question); "
                        "only an asked question can be answered")


class AnswerIn(Strict):
    question_id: Annotated[str, StringConstraints(min_length=1, max_length=MAX_QUESTION_ID)]
    yes: Flag


class GroundingOut(BaseModel):
    referent: str
    phrase: str
    label: str | None = Field(description="the map label the phrase names, if any")
    regions: dict[int, float] | None = Field(
        description="where the referent is believed to be: P(region); null if ungrounded")
    entropy: float | None = Field(description="of that distribution, bits")
    speaker: str = Field(description="who first named it")


class LanguageOut(BaseModel):
    """What was said to a map, where it is believed to be, and the question to ask."""

    descriptions: list[DescriptionOut]
    groundings: list[GroundingOut]
    speakers: list[SpeakerOut]
    regions: list[RegionOut] = Field(description="the map's regions after it was applied")

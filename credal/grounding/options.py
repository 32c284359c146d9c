"""The conventions of classifying a place from its objects, and their reading on an ontology.

docs/design.md §2.4 lists the choices a grounding has to make (who is in the domain, what is
observed, what a detection says). Each is a field of ``GroundingOptions`` with the
documented default, so a caller can change one without reimplementing grounding.
``Vocabulary`` resolves them against one ontology once: which concepts are the place
concepts, which labels the detector reports, which concepts each type instantiates. The
roots and the labels an option leaves unset are the ontology's own grounding roles
(``ontology.grounding``: declared in its file, or defaulted), so a person's ontology with
other names classifies without options.
"""

from __future__ import annotations

from dataclasses import dataclass

from credal.grounding.errors import GroundingError
from ontology.errors import Diagnostic
from ontology.grounding import NotClassifiableError, object_leaves
from ontology.model import Ontology


@dataclass(frozen=True)
class GroundingOptions:
    """How a place x and the objects detected in it become a grounded credal network.

    - ``place_root``: the place concepts reported are ``ontology.concepts_under(place_root)``;
      with ``observe_place_root``, place_root(x) is observed true (x is a place). ``None``
      takes the ontology's place root.
    - ``object_root``: ``None`` takes the ontology's object root.
    - ``labels``: the detector's label set; a detected object has its label true. ``None``
      takes the ontology's detector labels, or, when ``object_root`` is given, the leaves
      under it: concept names told to be under it that are not defined and have no
      concept included under them.
    - Which labels a detection sets false is the ontology's own declaration
      (``detection sets false ...``, ``ontology.grounding``; every other label by
      default), not an option: one declaration for every consumer.
    - ``self_pairs``: role nodes r(a, a) exist (x may be its own content, near is reflexive).
    - ``observe_contains``: contains(x, o) observed true for each detected object. Off by
      default: a robot can misidentify an object or see one through a door.
    - ``anonymous_objects``: extra individuals with no evidence at all (unseen objects).
    - ``place_type`` / ``object_type``: names of type declarations of the ontology; when
      set, C(a) exists only for the concepts of a's type (any other is false for a).
    """

    place_root: str | None = None
    observe_place_root: bool = True
    object_root: str | None = None
    labels: tuple[str, ...] | None = None
    self_pairs: bool = True
    contains_role: str = "contains"
    observe_contains: bool = False
    anonymous_objects: int = 0
    place_type: str | None = None
    object_type: str | None = None

    def __post_init__(self) -> None:
        if self.labels is not None:  # any iterable of names; stored hashable
            object.__setattr__(self, "labels", tuple(self.labels))


@dataclass(frozen=True)
class Vocabulary:
    """``GroundingOptions`` read against one ontology, checked once.

    ``place_root`` is the option's or the ontology's; ``place_allowed`` /
    ``object_allowed`` are the concept names instantiated for the place and for objects,
    or ``None`` when every concept is. ``negatives`` pairs each label with the labels a
    detection of it sets false (``sets_false``).
    """

    ontology: Ontology
    options: GroundingOptions
    place_root: str
    place_concepts: tuple[str, ...]
    labels: tuple[str, ...]
    place_allowed: frozenset[str] | None
    object_allowed: frozenset[str] | None
    negatives: tuple[tuple[str, tuple[str, ...]], ...]

    @classmethod
    def resolve(cls, ontology: Ontology, options: GroundingOptions) -> Vocabulary:
        if not isinstance(ontology, Ontology):
            raise TypeError(
                f"grounding needs a validated Ontology, got {type(ontology).__name__}"
            )
        place_root = place_root_of(ontology, options)
        if place_root not in ontology.concepts:
            raise GroundingError(f"place_root {place_root!r} is not a concept")
        if options.anonymous_objects < 0:
            raise GroundingError("anonymous_objects must be >= 0")
        if options.observe_contains and options.contains_role not in ontology.roles:
            raise GroundingError(f"contains_role {options.contains_role!r} is not a role")
        labels = _labels(ontology, options)
        return cls(
            ontology=ontology,
            options=options,
            place_root=place_root,
            place_concepts=ontology.concepts_under(place_root),
            labels=labels,
            place_allowed=_type_concepts(ontology, options.place_type, "place_type"),
            object_allowed=_type_concepts(ontology, options.object_type, "object_type"),
            negatives=_negatives(ontology, labels),
        )

    def sets_false(self, label: str) -> tuple[str, ...]:
        """The labels a detection of ``label`` sets false."""
        return dict(self.negatives)[label]


def leaf_labels(ontology: Ontology, object_root: str) -> tuple[str, ...]:
    """The concepts under ``object_root`` that are not defined and have nothing under them:
    what a detector can tell apart (Table, Chair, ... in the bundled ontology)."""
    return object_leaves(ontology, object_root)


def place_root_of(ontology: Ontology, options: GroundingOptions) -> str:
    """The place root classification observes: the option's, or the ontology's."""
    return options.place_root or _ontology_root(ontology, "place")


def _ontology_root(ontology: Ontology, kind: str) -> str:
    """The ontology's place or object root; ``NotClassifiableError`` saying what to
    declare when it has none or no labels under it (the words of
    ``ontology.require_classifiable``)."""
    roles = ontology.grounding
    reasons = [reason for about, reason in roles.missing_by_root() if about == kind]
    root = roles.place_root if kind == "place" else roles.object_root
    if reasons or root is None:
        raise NotClassifiableError([Diagnostic(None, reason) for reason in reasons])
    return root


def _labels(ontology: Ontology, options: GroundingOptions) -> tuple[str, ...]:
    if options.labels is None:
        if options.object_root is None:
            _ontology_root(ontology, "object")
            return ontology.grounding.detector_labels
        if options.object_root not in ontology.concepts:
            raise GroundingError(f"object_root {options.object_root!r} is not a concept")
        return leaf_labels(ontology, options.object_root)
    unknown = [label for label in options.labels if label not in ontology.concepts]
    if unknown:
        raise GroundingError(f"labels {unknown} are not concepts of the ontology")
    return tuple(dict.fromkeys(options.labels))


def _negatives(
    ontology: Ontology, labels: tuple[str, ...]
) -> tuple[tuple[str, tuple[str, ...]], ...]:
    """Per label, what the ontology declares a detection of it sets false (among the
    labels); a label the ontology does not list as a detector label (``labels`` given as
    an option) sets every other label false, the declarations' own default."""
    declared = ontology.grounding.negative_map
    out = []
    for label in labels:
        negated = declared.get(label, frozenset(labels) - {label})
        out.append((label, tuple(other for other in labels if other in negated)))
    return tuple(out)


def _type_concepts(ontology: Ontology, name: str | None, option: str) -> frozenset[str] | None:
    if name is None:
        return None
    if name not in ontology.types:
        declared = ", ".join(ontology.types) or "none"
        raise GroundingError(f"{option} {name!r} is not a declared type (declared: {declared})")
    return frozenset(ontology.types[name].concepts)

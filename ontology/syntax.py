"""The typed syntax tree of the CRALC language: concepts, axioms, declarations.

Every node is a frozen dataclass, so trees compare and hash by value: two
ontologies that say the same thing are equal, whatever file or format they came
from. Source positions ride along in ``Span`` fields excluded from comparison, so
validation can point at ``file:line:col`` without making positions part of the
meaning.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, TypeVar


@dataclass(frozen=True)
class Span:
    """Where a piece of syntax came from: a file (or ``<string>``), 1-based line and column."""

    source: str
    line: int
    column: int

    def __str__(self) -> str:
        return f"{self.source}:{self.line}:{self.column}"


def _span() -> Span | None:
    return field(default=None, compare=False, repr=False)


def _name_spans() -> tuple[Span | None, ...]:
    """Positions of the names in a list (one per name, or empty when unknown)."""
    return field(default=(), compare=False, repr=False)


_C = TypeVar("_C")


def _hashed_once(cls: type[_C]) -> type[_C]:
    """``cls`` hashing each instance once: the dataclass hash of a tree walks the whole
    tree, and grounding looks every (sub-expression, individual) pair up in its memo and
    its cost walk several times. The hash is not pickled: another process salts strings
    anew."""
    by_value = cls.__hash__

    def __hash__(self: _C) -> int:  # noqa: N807 - the method it replaces
        cached: int | None = self.__dict__.get("_hash")
        if cached is None:
            cached = by_value(self)
            object.__setattr__(self, "_hash", cached)
        return cached

    def __getstate__(self: _C) -> dict[str, object]:  # noqa: N807 - pickle's hook
        return {k: v for k, v in self.__dict__.items() if k != "_hash"}

    cls.__hash__ = __hash__  # type: ignore[method-assign,assignment]
    cls.__getstate__ = __getstate__  # type: ignore[assignment]
    return cls


# ---------------------------------------------------------------------------
# Concepts
# ---------------------------------------------------------------------------


class Concept:
    """Base of all concept expressions (ALC); each subclass has a ``span`` field."""

    __slots__ = ()
    span: Span | None


@dataclass(frozen=True)
class Top(Concept):
    """⊤: every individual."""

    span: Span | None = _span()


@dataclass(frozen=True)
class Bottom(Concept):
    """⊥: no individual."""

    span: Span | None = _span()


@dataclass(frozen=True)
class ConceptName(Concept):
    """A named (atomic) concept such as ``Office``."""

    name: str
    span: Span | None = _span()


@_hashed_once
@dataclass(frozen=True)
class And(Concept):
    """Conjunction C1 ⊓ ... ⊓ Cn (n >= 2)."""

    operands: tuple[Concept, ...]
    span: Span | None = _span()


@_hashed_once
@dataclass(frozen=True)
class Or(Concept):
    """Disjunction C1 ⊔ ... ⊔ Cn (n >= 2)."""

    operands: tuple[Concept, ...]
    span: Span | None = _span()


@_hashed_once
@dataclass(frozen=True)
class Not(Concept):
    """Negation ¬C."""

    operand: Concept
    span: Span | None = _span()


@_hashed_once
@dataclass(frozen=True)
class Exists(Concept):
    """Existential restriction ∃r.C: some r-successor is a C. ``role_span`` locates ``r``."""

    role: str
    filler: Concept
    span: Span | None = _span()
    role_span: Span | None = _span()


@_hashed_once
@dataclass(frozen=True)
class Forall(Concept):
    """Universal restriction ∀r.C: every r-successor is a C. ``role_span`` locates ``r``."""

    role: str
    filler: Concept
    span: Span | None = _span()
    role_span: Span | None = _span()


# ---------------------------------------------------------------------------
# Intervals and axioms
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Interval:
    """A probability interval [lower, upper]; validation checks 0 <= lower <= upper <= 1."""

    lower: float
    upper: float
    span: Span | None = _span()


class Axiom:
    """Base of all axioms; each subclass has a ``span`` field."""

    __slots__ = ()
    span: Span | None


@dataclass(frozen=True)
class ConceptDeclaration(Axiom):
    """``concept A, B``: introduces concept names, so a typo elsewhere is an unknown name.

    ``name_spans`` locates each name, so a diagnostic can point at the name itself.
    """

    names: tuple[str, ...]
    span: Span | None = _span()
    name_spans: tuple[Span | None, ...] = _name_spans()


@dataclass(frozen=True)
class RoleDeclaration(Axiom):
    """``role r, s``: introduces role names (``name_spans`` locates each)."""

    names: tuple[str, ...]
    span: Span | None = _span()
    name_spans: tuple[Span | None, ...] = _name_spans()


@dataclass(frozen=True)
class TypeDeclaration(Axiom):
    """``type place: Environment, Office``: the concepts instantiated for individuals of a type.

    Grounding only creates nodes C(a) for the concepts of a's type, which is what keeps
    grounded networks small when an ontology mixes places and objects. ``name_spans``
    locates each entry of ``concepts``.
    """

    name: str
    concepts: tuple[str, ...]
    span: Span | None = _span()
    name_spans: tuple[Span | None, ...] = _name_spans()


@dataclass(frozen=True)
class Inclusion(Axiom):
    """C ⊑ D with C a concept name: every C is a D, so P(C | ¬D) = 0."""

    name: str
    superconcept: Concept
    span: Span | None = _span()


@dataclass(frozen=True)
class Definition(Axiom):
    """C ≡ D with C a concept name: C is exactly D (a deterministic node when grounded)."""

    name: str
    body: Concept
    span: Span | None = _span()


@dataclass(frozen=True)
class ProbabilisticInclusion(Axiom):
    """P(C | D) ∈ [a, b] with C a concept name; a prior P(C) ∈ [a, b] has ``given = Top()``."""

    name: str
    given: Concept
    interval: Interval
    span: Span | None = _span()

    @property
    def is_prior(self) -> bool:
        return isinstance(self.given, Top)


@dataclass(frozen=True)
class RoleAssessment(Axiom):
    """P(r) ∈ [a, b]: for every ordered pair (x, y), P(r(x, y)) ∈ [a, b]."""

    role: str
    interval: Interval
    span: Span | None = _span()


# ---------------------------------------------------------------------------
# Grounding declarations: the roles concepts play when places are classified
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class RootDeclaration(Axiom):
    """``place root Environment`` or ``object root Object``: the concept every place (every
    detected object) is an instance of; the place and object concepts are those under it."""

    kind: Literal["place", "object"]
    name: str
    span: Span | None = _span()
    name_span: Span | None = _span()


@dataclass(frozen=True)
class LabelDeclaration(Axiom):
    """``detector labels Table, Chair`` (what a detector reports) or ``region labels Office,
    Hallway`` (the labels of a map's regions, which exclude each other)."""

    kind: Literal["detector", "region"]
    names: tuple[str, ...]
    span: Span | None = _span()
    name_spans: tuple[Span | None, ...] = _name_spans()


@dataclass(frozen=True)
class DetectionRule(Axiom):
    """``detection [of L] sets false ...``: the labels a detected object does not have.

    ``label`` None is the rule for every detector label without one of its own.
    ``sets_false`` lists the labels set false (``()`` for ``nothing``), or is None for
    ``other labels``: every detector label but the detected one and those in ``keeps``
    (``other labels except Board``). ``name_spans`` locates the names of ``sets_false``
    or of ``keeps``.
    """

    label: str | None
    sets_false: tuple[str, ...] | None
    keeps: tuple[str, ...] = ()
    span: Span | None = _span()
    label_span: Span | None = _span()
    name_spans: tuple[Span | None, ...] = _name_spans()


#: The statements that declare grounding roles rather than say something about concepts.
GROUNDING_DECLARATIONS = (RootDeclaration, LabelDeclaration, DetectionRule)


def concept_names_in(concept: Concept) -> set[str]:
    """All concept names that occur in ``concept``."""
    match concept:
        case ConceptName(name=name):
            return {name}
        case And(operands=ops) | Or(operands=ops):
            return set().union(*(concept_names_in(op) for op in ops))
        case Not(operand=op):
            return concept_names_in(op)
        case Exists(filler=filler) | Forall(filler=filler):
            return concept_names_in(filler)
        case _:
            return set()


def role_names_in(concept: Concept) -> set[str]:
    """All role names that occur in ``concept``."""
    match concept:
        case And(operands=ops) | Or(operands=ops):
            return set().union(*(role_names_in(op) for op in ops))
        case Not(operand=op):
            return role_names_in(op)
        case Exists(role=role, filler=filler) | Forall(role=role, filler=filler):
            return {role} | role_names_in(filler)
        case _:
            return set()

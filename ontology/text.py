"""Reader and writer of the CRALC text format (``.cralc`` files).

A file is a sequence of statements in any order, ``#`` comments to end of line::

    ontology <https://example.org/indoor#>        # optional: the ontology's IRI
    concept Object, Environment, Table, Chair, Desk
    role near
    type object: Object, Table, Chair, Desk       # optional
    P(Object) in [0.2, 0.8]                       # a prior (a role name: P(r) of the role)
    Table sub Object                              # an inclusion
    P(Table | Object) in [0.2, 0.8]               # a probabilistic inclusion
    Desk equiv Table and some near.Chair          # a definition
    place root Environment                        # grounding roles (ontology.grounding)
    object root Object
    detector labels Table, Chair
    region labels Office, Hallway
    detection sets false other labels             # what a detection says of other labels
    detection of Chair sets false nothing

Operators, loosest first: ``or``, ``and``, then the prefix operators ``not``, ``some r.``,
``only r.`` (so ``some r.A and B`` is ``(some r.A) and B``); ``top`` and ``bottom``. The
Unicode symbols ⊑ ≡ ⊓ ⊔ ¬ ∃ ∀ ⊤ ⊥ ∈ may replace ``sub equiv and or not some only top
bottom in``.

Parsing is a lark LALR grammar with positions on every node, so validation reports
``file:line:col``; ``ontology.parsing`` feeds it tokens, words its syntax errors and
resynchronises after one, so a file reports all of them. ``P(x) in [a, b]`` is a role
assessment when ``x`` is declared as a role (declarations may come after the use), else a
prior. Printing (``dumps``) is canonical, each concept and axiom printed by
``ontology.printer``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from lark import Lark, Token, Transformer, Tree, v_args
from lark.tree import Meta

from ontology.errors import Diagnostic, OntologyError, OntologyFormatError
from ontology.files import replace_atomically
from ontology.model import Ontology
from ontology.parsing import IRI_PATTERN, NAME_PATTERN, NUMBER_PATTERN, parse_tokens
from ontology.printer import format_axiom, is_iri
from ontology.syntax import (
    GROUNDING_DECLARATIONS,
    And,
    Axiom,
    Bottom,
    Concept,
    ConceptDeclaration,
    ConceptName,
    Definition,
    DetectionRule,
    Exists,
    Forall,
    Inclusion,
    Interval,
    LabelDeclaration,
    Not,
    Or,
    ProbabilisticInclusion,
    RoleAssessment,
    RoleDeclaration,
    RootDeclaration,
    Span,
    Top,
    TypeDeclaration,
)

__all__ = ["MAX_CONCEPT_DEPTH", "MAX_CONCEPT_SIZE", "dumps", "parse", "parse_concept", "read",
           "write"]

#: Most operators nested inside one another in one concept expression. Grounding,
#: printing and comparing an expression recurse once per level: 32 is far beyond what a
#: person writes and keeps those walks a small fraction of the recursion limit.
MAX_CONCEPT_DEPTH = 32
#: Most names and operators in one concept expression; a longer one is generated, not
#: written, and every one of its parts is grounded once per individual.
MAX_CONCEPT_SIZE = 1024

_GRAMMAR = r"""
statement: _statement
concept_only: concept

_statement: header | concept_declaration | role_declaration | type_declaration
          | inclusion | definition | probability
          | place_root | object_root | detector_labels | region_labels
          | default_negatives | label_negatives

header: "ontology" IRI
concept_declaration: "concept" _names
role_declaration: "role" _names
type_declaration: "type" NAME ":" _names
_names: NAME ("," NAME)*

inclusion: concept _sub concept
definition: concept _equiv concept
probability: "P" "(" concept ["|" concept] ")" _in interval
interval: "[" NUMBER "," NUMBER "]"

place_root: "place" "root" NAME
object_root: "object" "root" NAME
detector_labels: "detector" "labels" _names
region_labels: "region" "labels" _names
default_negatives: "detection" "sets" "false" _negated
label_negatives: "detection" "of" detected "sets" "false" _negated
detected: _names
_negated: listed_labels | other_labels | no_labels
listed_labels: _names
other_labels: "other" "labels" ("except" _names)?
no_labels: "nothing"

?concept: conjunction
        | conjunction (_or conjunction)+ -> disjunction
?conjunction: prefix
            | prefix (_and prefix)+ -> conjunction
?prefix: _not prefix -> negation
       | _some NAME "." prefix -> exists
       | _only NAME "." prefix -> forall
       | atom
?atom: NAME -> name
     | _top -> top
     | _bottom -> bottom
     | "(" concept ")"

_sub: "sub" | "⊑"
_equiv: "equiv" | "≡"
_and: "and" | "⊓"
_or: "or" | "⊔"
_not: "not" | "¬"
_some: "some" | "∃"
_only: "only" | "∀"
_top: "top" | "⊤"
_bottom: "bottom" | "⊥"
_in: "in" | "∈"

NAME: /{name}/
NUMBER: /{number}/
IRI: /{iri}/
""".replace("{name}", NAME_PATTERN).replace("{number}", NUMBER_PATTERN).replace(
    "{iri}", IRI_PATTERN)


@cache
def _parser() -> Lark:
    # One start symbol for a statement of a file, one for a lone concept expression
    # (queries).
    # Its tables only: tokens come from ontology.parsing, which knows the soft keywords.
    return Lark(_GRAMMAR, parser="lalr", lexer="basic", propagate_positions=True,
                maybe_placeholders=True,
                start=["statement", "concept_only"])


def parse(text: str, source: str = "<string>") -> Ontology:
    """Parse the text of an ontology; ``source`` names it in error messages."""
    trees, diagnostics = parse_tokens(_parser(), text, source, "statement", recover=True)
    builder = _Builder(source)
    statements = []
    for tree in trees:
        oversized = _oversized_concepts(tree, source)
        diagnostics += oversized
        if not oversized:
            statements.append(builder.transform(tree).children[0])
    axioms, iri = _resolve(statements, builder.diagnostics)
    diagnostics += builder.diagnostics
    if diagnostics:
        raise OntologyFormatError(sorted(diagnostics, key=_position))
    return Ontology(tuple(axioms), iri)


def _position(diagnostic: Diagnostic) -> tuple[int, int]:
    span = diagnostic.span
    return (span.line, span.column) if span is not None else (0, 0)


def parse_concept(text: str, source: str = "<query>") -> Concept:
    """Parse one concept expression, e.g. ``Room and not some contains.Desk``.

    Only syntax is checked: whether the names exist depends on the ontology it is used with.
    """
    trees, diagnostics = parse_tokens(_parser(), text, source, "concept_only", recover=False)
    if not diagnostics:
        diagnostics = _oversized_concepts(trees[0], source)
    if diagnostics:
        raise OntologyFormatError(diagnostics)
    concept = _Builder(source).transform(trees[0]).children[0]
    assert isinstance(concept, Concept), "the concept_only rule builds one concept"
    return concept


def read(path: str | os.PathLike[str]) -> Ontology:
    """Read a ``.cralc`` file (UTF-8). Problems without a position name the file in the
    message, as every reader's do."""
    try:
        data = Path(path).read_bytes()
    except OSError as error:
        raise OntologyFormatError(
            [Diagnostic(None, f"{path}: cannot read: {error.strerror or error}")]
        ) from error
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        column = error.start - data.rfind(b"\n", 0, error.start)
        raise OntologyFormatError([Diagnostic(
            Span(str(path), line, column),
            f"not UTF-8 text: byte {data[error.start]:#04x} cannot be decoded ({error.reason})",
        )]) from error
    return parse(text, source=str(path))


def dumps(ontology: Ontology) -> str:
    """The whole canonical text, one statement per line: the ``ontology`` header, one
    ``concept`` and one ``role`` declaration, the ``type`` declarations, the grounding
    declarations (roots, labels, then the default rule of negative labels before those of
    single labels), then every other axiom in the ontology's order."""
    if ontology.iri is not None and not is_iri(ontology.iri):
        raise OntologyError([Diagnostic(
            None, f"IRI {ontology.iri!r} cannot be written in an ontology header")])
    header = [f"ontology <{ontology.iri}>"] if ontology.iri is not None else []
    declarations = []
    if ontology.concepts:
        declarations.append(format_axiom(ConceptDeclaration(ontology.concepts)))
    if ontology.roles:
        declarations.append(format_axiom(RoleDeclaration(ontology.roles)))
    types = [format_axiom(t) for t in ontology.types.values()]
    grounding = [format_axiom(a) for a in _grounding_in_order(ontology)]
    skipped = (ConceptDeclaration, RoleDeclaration, TypeDeclaration, *GROUNDING_DECLARATIONS)
    statements = [format_axiom(a) for a in ontology.axioms if not isinstance(a, skipped)]
    blocks = (header, declarations, types, grounding, statements)
    return "\n\n".join("\n".join(block) for block in blocks if block) + "\n"


def _grounding_in_order(ontology: Ontology) -> list[Axiom]:
    def rank(axiom: Axiom) -> int:
        match axiom:
            case RootDeclaration(kind=kind):
                return 0 if kind == "place" else 1
            case LabelDeclaration(kind=kind):
                return 2 if kind == "detector" else 3
            case DetectionRule(label=label):
                return 4 if label is None else 5
        return 6

    declared = [a for a in ontology.axioms if isinstance(a, GROUNDING_DECLARATIONS)]
    return sorted(declared, key=rank)


def write(ontology: Ontology, path: str | os.PathLike[str]) -> None:
    """Write ``dumps(ontology)`` to ``path`` atomically: readers see the old or the new file,
    never half of one."""
    replace_atomically(path, dumps(ontology))


# ---------------------------------------------------------------------------
# Concept sizes (checked before anything recurses over a tree)
# ---------------------------------------------------------------------------


#: The parse-tree nodes that are concept expressions (parentheses make none): operators
#: nest, names and constants end an expression.
_OPERATOR_NODES = frozenset({"disjunction", "conjunction", "negation", "exists", "forall"})
_CONCEPT_NODES = _OPERATOR_NODES | {"name", "top", "bottom"}


def _oversized_concepts(tree: Tree[Token], source: str) -> list[Diagnostic]:
    """One diagnostic per concept expression with more than ``MAX_CONCEPT_DEPTH`` operators
    inside one another, or more than ``MAX_CONCEPT_SIZE`` parts. The walk is iterative:
    it runs before anything recurses over the tree (building, validating, grounding)."""
    problems: list[Diagnostic] = []
    sizes: dict[int, tuple[Tree[Token], int]] = {}  # id of a root -> (the root, its size)
    too_deep: set[int] = set()
    stack: list[tuple[Tree[Token], int, Tree[Token] | None]] = [(tree, 0, None)]
    while stack:
        node, depth, root = stack.pop()
        if node.data in _CONCEPT_NODES:
            root = root or node
            depth += node.data in _OPERATOR_NODES
            kept, size = sizes.get(id(root), (root, 0))
            sizes[id(root)] = (kept, size + 1)
            if depth > MAX_CONCEPT_DEPTH and id(root) not in too_deep:
                too_deep.add(id(root))
                problems.append(Diagnostic(_span_of(node, source), (
                    f"concept expression nested more than {MAX_CONCEPT_DEPTH} deep "
                    "(not, some, only, and, or inside one another)")))
        else:
            root, depth = None, 0
        stack.extend((child, depth, root) for child in node.children if isinstance(child, Tree))
    problems += [
        Diagnostic(_span_of(root, source),
                   f"concept expression of {size} names and operators; at most "
                   f"{MAX_CONCEPT_SIZE}")
        for root, size in sizes.values() if size > MAX_CONCEPT_SIZE
    ]
    return problems


def _span_of(node: Tree[Token], source: str) -> Span | None:
    meta = node.meta
    return None if meta.empty else Span(source, meta.line, meta.column)


# ---------------------------------------------------------------------------
# Tree -> syntax nodes
# ---------------------------------------------------------------------------


@dataclass
class _Probability:
    """``P(x | given) in [a, b]`` before it is known whether ``x`` is a concept or a role."""

    subject: Concept
    given: Concept | None
    interval: Interval
    span: Span


@dataclass
class _Header:
    iri: str
    span: Span


@dataclass(frozen=True)
class _Negated:
    """What ``sets false`` is followed by, before the rule knows its label."""

    sets_false: tuple[str, ...] | None
    keeps: tuple[str, ...]
    name_spans: tuple[Span, ...]

    def rule(self, label: str | None, label_span: Span | None, span: Span) -> DetectionRule:
        return DetectionRule(label, self.sets_false, self.keeps, span, label_span,
                              self.name_spans)


class _Builder(Transformer[Token, Tree[object]]):
    """Builds syntax nodes with spans; collects (does not raise) left-side errors."""

    def __init__(self, source: str) -> None:
        super().__init__()
        self.source = source
        self.diagnostics: list[Diagnostic] = []

    def _at(self, item: Meta | Token) -> Span:
        # Every node and token of a parse has a position (propagate_positions).
        assert item.line is not None and item.column is not None
        return Span(self.source, item.line, item.column)

    def _name(self, side: Concept, what: str) -> str | None:
        if isinstance(side, ConceptName):
            return side.name
        self.diagnostics.append(Diagnostic(
            side.span, f"left side of {what} must be a concept name"
        ))
        return None

    # -- statements --------------------------------------------------------------
    @v_args(meta=True)
    def header(self, meta: Meta, children: list[Token]) -> _Header:
        return _Header(str(children[0])[1:-1], self._at(meta))

    @v_args(meta=True)
    def concept_declaration(self, meta: Meta, names: list[Token]) -> ConceptDeclaration:
        return ConceptDeclaration(tuple(map(str, names)), self._at(meta),
                                  tuple(self._at(n) for n in names))

    @v_args(meta=True)
    def role_declaration(self, meta: Meta, names: list[Token]) -> RoleDeclaration:
        return RoleDeclaration(tuple(map(str, names)), self._at(meta),
                               tuple(self._at(n) for n in names))

    @v_args(meta=True)
    def type_declaration(self, meta: Meta, children: list[Token]) -> TypeDeclaration:
        name, *concepts = children
        return TypeDeclaration(str(name), tuple(map(str, concepts)), self._at(meta),
                               tuple(self._at(c) for c in concepts))

    @v_args(meta=True)
    def place_root(self, meta: Meta, children: list[Token]) -> RootDeclaration:
        return RootDeclaration("place", str(children[0]), self._at(meta), self._at(children[0]))

    @v_args(meta=True)
    def object_root(self, meta: Meta, children: list[Token]) -> RootDeclaration:
        return RootDeclaration("object", str(children[0]), self._at(meta), self._at(children[0]))

    @v_args(meta=True)
    def detector_labels(self, meta: Meta, names: list[Token]) -> LabelDeclaration:
        return LabelDeclaration("detector", tuple(map(str, names)), self._at(meta),
                                tuple(self._at(n) for n in names))

    @v_args(meta=True)
    def region_labels(self, meta: Meta, names: list[Token]) -> LabelDeclaration:
        return LabelDeclaration("region", tuple(map(str, names)), self._at(meta),
                                tuple(self._at(n) for n in names))

    @v_args(meta=True)
    def default_negatives(self, meta: Meta, children: list[_Negated]) -> list[DetectionRule]:
        (negated,) = children
        return [negated.rule(None, None, self._at(meta))]

    @v_args(meta=True)
    def label_negatives(self, meta: Meta,
                        children: tuple[list[Token], _Negated]) -> list[DetectionRule]:
        """``detection of A, B sets false ...`` is one rule per label, as it means."""
        detected, negated = children
        return [negated.rule(str(label), self._at(label), self._at(meta)) for label in detected]

    def detected(self, names: list[Token]) -> list[Token]:
        return names

    def listed_labels(self, names: list[Token]) -> _Negated:
        return _Negated(tuple(map(str, names)), (), tuple(self._at(n) for n in names))

    def other_labels(self, names: list[Token]) -> _Negated:
        return _Negated(None, tuple(map(str, names)), tuple(self._at(n) for n in names))

    def no_labels(self, children: list[Token]) -> _Negated:
        return _Negated((), (), ())

    @v_args(meta=True)
    def inclusion(self, meta: Meta, children: list[Concept]) -> Inclusion | None:
        name = self._name(children[0], "an inclusion")
        return None if name is None else Inclusion(name, children[1], self._at(meta))

    @v_args(meta=True)
    def definition(self, meta: Meta, children: list[Concept]) -> Definition | None:
        name = self._name(children[0], "a definition")
        return None if name is None else Definition(name, children[1], self._at(meta))

    @v_args(meta=True, inline=True)
    def probability(self, meta: Meta, subject: Concept, given: Concept | None,
                    interval: Interval) -> _Probability:
        return _Probability(subject, given, interval, self._at(meta))

    @v_args(meta=True)
    def interval(self, meta: Meta, bounds: list[Token]) -> Interval:
        return Interval(float(bounds[0]), float(bounds[1]), self._at(meta))

    # -- concepts ----------------------------------------------------------------
    @v_args(meta=True)
    def disjunction(self, meta: Meta, operands: list[Concept]) -> Or:
        return Or(tuple(operands), self._at(meta))

    @v_args(meta=True)
    def conjunction(self, meta: Meta, operands: list[Concept]) -> And:
        return And(tuple(operands), self._at(meta))

    @v_args(meta=True)
    def negation(self, meta: Meta, children: list[Concept]) -> Not:
        return Not(children[0], self._at(meta))

    @v_args(meta=True, inline=True)
    def exists(self, meta: Meta, role: Token, filler: Concept) -> Exists:
        return Exists(str(role), filler, self._at(meta), self._at(role))

    @v_args(meta=True, inline=True)
    def forall(self, meta: Meta, role: Token, filler: Concept) -> Forall:
        return Forall(str(role), filler, self._at(meta), self._at(role))

    @v_args(meta=True)
    def name(self, meta: Meta, children: list[Token]) -> ConceptName:
        return ConceptName(str(children[0]), self._at(children[0]))

    @v_args(meta=True)
    def top(self, meta: Meta, children: list[Token]) -> Top:
        return Top(self._at(meta))

    @v_args(meta=True)
    def bottom(self, meta: Meta, children: list[Token]) -> Bottom:
        return Bottom(self._at(meta))


def _resolve(statements: Sequence[object], diagnostics: list[Diagnostic]
             ) -> tuple[list[Axiom], str | None]:
    """Turn ``P(x) in [a, b]`` into a role assessment or a probabilistic inclusion, now that
    all role declarations are known; pick up the (single) header."""
    concepts = {n for s in statements if isinstance(s, ConceptDeclaration) for n in s.names}
    # A name declared as both is an error anyway; reading it as a concept avoids follow-ups.
    roles = {n for s in statements if isinstance(s, RoleDeclaration) for n in s.names} - concepts
    headers = [s for s in statements if isinstance(s, _Header)]
    diagnostics += [
        Diagnostic(h.span, f"a second ontology header (first at {headers[0].span})")
        for h in headers[1:]
    ]
    axioms: list[Axiom] = []
    for statement in statements:
        if isinstance(statement, _Probability):
            statement = _probability_axiom(statement, roles, diagnostics)
        if isinstance(statement, list):  # the rules of negative labels
            axioms += statement
        elif isinstance(statement, Axiom):
            axioms.append(statement)
    return axioms, headers[0].iri if headers else None


def _probability_axiom(p: _Probability, roles: set[str],
                       diagnostics: list[Diagnostic]) -> Axiom | None:
    if not isinstance(p.subject, ConceptName):
        diagnostics.append(Diagnostic(
            p.subject.span, "left side of a probability P(C | D) must be a concept or role name"
        ))
        return None
    if p.given is None and p.subject.name in roles:
        return RoleAssessment(p.subject.name, p.interval, p.span)
    return ProbabilisticInclusion(p.subject.name, p.given or Top(), p.interval, p.span)

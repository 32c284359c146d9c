"""The canonical printer of the CRALC text format's concepts, intervals and axioms (the
parser, and ``dumps`` of a whole ontology, live in ``ontology.text``).

Plain ASCII, deterministic; parentheses only where precedence needs them, and around a
conjunction directly inside a conjunction (or a disjunction inside a disjunction), so
the tree comes back as it was; floats by ``repr``. No dependency on lark, so validation
can print concepts without loading the parser.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from ontology.syntax import (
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
    Top,
    TypeDeclaration,
)

#: Words of the text format that cannot be used as names.
KEYWORDS = frozenset(
    {"concept", "role", "type", "ontology", "sub", "equiv", "and", "or", "not", "some",
     "only", "top", "bottom", "in", "P"}
)

#: Words of the grounding declarations (``place root X``, ``detection of L sets false
#: other labels except M``, ...). They are keywords only where such a declaration has
#: them, so roles and types may still be named ``place`` or ``object``; a concept may not,
#: because a concept name can start a statement (``place sub X``) or sit where ``other``
#: and ``nothing`` may.
GROUNDING_WORDS = frozenset(
    {"place", "object", "root", "detector", "region", "labels", "detection", "of", "sets",
     "false", "other", "except", "nothing"}
)

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_IRI = re.compile(r"[^<>\s]*")
_LINE_WIDTH = 100

# Binding strength: the higher, the tighter (a prefix operator binds tighter than `and`).
_OR, _AND, _PREFIX, _ATOM = 1, 2, 3, 4


def is_name(text: str, kind: str = "concept") -> bool:
    """Whether ``text`` can be written as a name of ``kind`` (concept, role or type) in the
    text format."""
    reserved = KEYWORDS | GROUNDING_WORDS if kind == "concept" else KEYWORDS
    return _NAME.fullmatch(text) is not None and text not in reserved


def is_iri(text: str) -> bool:
    """Whether ``text`` can be written between the ``<`` and ``>`` of an ``ontology`` header."""
    return _IRI.fullmatch(text) is not None


def format_concept(concept: Concept) -> str:
    """The canonical text of a concept expression, e.g. ``Room and some contains.Desk``."""
    match concept:
        case Top():
            return "top"
        case Bottom():
            return "bottom"
        case ConceptName(name=name):
            return name
        case And(operands=operands):
            return " and ".join(_operand(op, above=_AND) for op in operands)
        case Or(operands=operands):
            return " or ".join(_operand(op, above=_OR) for op in operands)
        case Not(operand=operand):
            return "not " + _operand(operand, above=_PREFIX - 1)
        case Exists(role=role, filler=filler):
            return f"some {role}." + _operand(filler, above=_PREFIX - 1)
        case Forall(role=role, filler=filler):
            return f"only {role}." + _operand(filler, above=_PREFIX - 1)
    raise TypeError(f"not a concept expression: {concept!r}")


def _operand(concept: Concept, above: int) -> str:
    """``concept`` as an operand of an operator of strength ``above``: parenthesised when it
    binds no tighter than that operator (so same-operator nesting keeps its parentheses)."""
    text = format_concept(concept)
    return f"({text})" if _strength(concept) <= above else text


def _strength(concept: Concept) -> int:
    if isinstance(concept, Or):
        return _OR
    if isinstance(concept, And):
        return _AND
    if isinstance(concept, Not | Exists | Forall):
        return _PREFIX
    return _ATOM


def format_interval(interval: Interval) -> str:
    return f"[{interval.lower!r}, {interval.upper!r}]"


def format_axiom(axiom: Axiom) -> str:
    """One axiom as one statement of the text format."""
    match axiom:
        case ConceptDeclaration(names=names):
            return _listing("concept ", names)
        case RoleDeclaration(names=names):
            return _listing("role ", names)
        case TypeDeclaration(name=name, concepts=concepts):
            return _listing(f"type {name}: ", concepts)
        case Inclusion(name=name, superconcept=superconcept):
            return _wrapped(f"{name} sub ", superconcept)
        case Definition(name=name, body=body):
            return _wrapped(f"{name} equiv ", body)
        case ProbabilisticInclusion(name=name, given=given, interval=interval):
            condition = "" if axiom.is_prior else f" | {format_concept(given)}"
            return f"P({name}{condition}) in {format_interval(interval)}"
        case RoleAssessment(role=role, interval=interval):
            return f"P({role}) in {format_interval(interval)}"
        case RootDeclaration(kind=kind, name=name):
            return f"{kind} root {name}"
        case LabelDeclaration(kind=kind, names=names):
            return _listing(f"{kind} labels ", names)
        case DetectionRule():
            return _detection_rule(axiom)
    raise TypeError(f"not an axiom: {axiom!r}")


def _detection_rule(axiom: DetectionRule) -> str:
    head = "detection" + (f" of {axiom.label}" if axiom.label is not None else "") + " sets false "
    if axiom.sets_false is None:
        if not axiom.keeps:
            return head + "other labels"
        return _listing(head + "other labels except ", axiom.keeps)
    return _listing(head, axiom.sets_false) if axiom.sets_false else head + "nothing"


def _wrapped(head: str, body: Concept) -> str:
    """``head`` and ``body`` on one line, or, when too long, one top-level operand of the
    body's ``and``/``or`` per continuation line."""
    line = head + format_concept(body)
    if len(line) <= _LINE_WIDTH or not isinstance(body, And | Or):
        return line
    above, keyword = (_AND, "and") if isinstance(body, And) else (_OR, "or")
    first, *rest = (_operand(op, above) for op in body.operands)
    return "\n".join([head + first, *(f"    {keyword} {text}" for text in rest)])


def _listing(head: str, names: Sequence[str]) -> str:
    """``head`` followed by comma-separated names, wrapped with an indent to stay readable."""
    lines = [head]
    for index, name in enumerate(names):
        item = name + ("," if index < len(names) - 1 else "")
        if lines[-1] != head and len(lines[-1]) + 1 + len(item) > _LINE_WIDTH:
            lines[-1] = lines[-1].rstrip()
            lines.append("    ")
        lines[-1] += item + " "
    return "\n".join(line.rstrip() for line in lines)

"""What an OWL import did with what CRALC cannot say: findings, grouped by kind.

A real OWL file (a Protégé tutorial ontology, a robotics standard) has hundreds of axioms
outside ALC-with-intervals, most of them of a few kinds: pairwise disjoint siblings,
individuals, cardinalities. A report of one line per axiom buries the few that matter,
so findings are grouped: one line per kind, with its count and up to three examples,
then a summary. Each finding is either a construct **left out** (the import says less
than the file) or a **change** (said differently: disjointness folded into an
inclusion, a name renamed, a default interval given, a cardinality weakened to ``some``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ontology.errors import Diagnostic

UNSUPPORTED = ": not supported: "
"""What a strict import says of a construct CRALC cannot express, after the file's name
(``errors``), so that ``ontology.formats.read_ontology`` knows such a refusal."""

#: How many examples a line of the report names.
EXAMPLES = 3


@dataclass(frozen=True)
class Finding:
    """One construct of ``kind`` the import could not take as it is, at ``example``:
    left out, or imported after ``change`` (what was done, e.g. "folded into an
    inclusion")."""

    kind: str
    example: str
    change: str | None = None


@dataclass
class _Group:
    kind: str
    change: str | None
    count: int = 0
    examples: list[str] = field(default_factory=list)

    @property
    def left_out(self) -> bool:
        return self.change is None


@dataclass
class ImportReport:
    """The findings of one import, in the order their kinds were first met."""

    source: str
    groups: dict[tuple[str, str | None], _Group] = field(default_factory=dict)

    def add(self, finding: Finding) -> None:
        key = (finding.kind, finding.change)
        group = self.groups.setdefault(key, _Group(finding.kind, finding.change))
        group.count += 1
        if len(group.examples) < EXAMPLES and finding.example not in group.examples:
            group.examples.append(finding.example)

    def __bool__(self) -> bool:
        return bool(self.groups)

    @property
    def left_out(self) -> int:
        """How many constructs the ontology does not have."""
        return sum(g.count for g in self.groups.values() if g.left_out)

    @property
    def changed(self) -> int:
        return sum(g.count for g in self.groups.values() if not g.left_out)

    def lines(self) -> list[str]:
        """One line per kind (left out first, then changes), without the file name."""
        return [
            (f"left out: {g.kind}" if g.left_out else f"changed: {g.kind}, {g.change}")
            + f": {g.count}, e.g. {'; '.join(g.examples)}"
            for g in self._ordered()
        ]

    def _ordered(self) -> list[_Group]:
        return sorted(self.groups.values(), key=lambda g: not g.left_out)

    def summary(self, concepts: int, roles: int, axioms: int) -> str:
        return (
            f"imported the ALC part: {_count(concepts, 'concept')}, {_count(roles, 'role')}, "
            f"{_count(axioms, 'axiom')}; {_count(self.left_out, 'construct')} left out and "
            f"{self.changed} changed, of {_count(len(self.groups), 'kind')}"
        )

    def errors(self) -> list[Diagnostic]:
        """The findings as the errors of a strict import: one per kind, naming the file."""
        return [
            Diagnostic(None, f"{self.source}{UNSUPPORTED}{g.kind}: {g.count}, "
                             f"e.g. {'; '.join(g.examples)}")
            for g in self._ordered()
        ]


def _count(number: int, noun: str) -> str:
    return f"{number} {noun}{'' if number == 1 else 's'}"

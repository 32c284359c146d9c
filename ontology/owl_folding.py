"""The shape of every imported class: what an OWL file says of it, made into what CRALC
allows, one way to give each concept its probability and no cycle.

An OWL file may give a class several superclass axioms, a definition and superclasses,
two definitions, equivalences between named classes stated both ways, disjointness, and
cycles (A sub B, B sub A). ``Shapes`` collects what the reader found and ``axioms()``
settles it, reporting each decision (``ontology.owl_report``):

1. a class keeps its first definition; a named equivalence A = B defines whichever of
   the two has no definition yet;
2. a defined class keeps its definition, and its superclasses are left out (CRALC gives
   each concept its probability one way: a definition is deterministic);
3. the superclasses of a class become one inclusion, joined with ``and``;
4. axioms are added definitions first, then inclusions, then conditionals; one whose
   "uses" arcs would close a cycle is left out;
5. disjointness A/B becomes ``not B`` in A's inclusion or ``not A`` in B's: the class later
   in a parents-first order takes it, so the new arc follows the order and closes no
   cycle; if only the earlier one has an inclusion, it takes it when that closes no cycle;
   a pair where neither has an inclusion is left out;
6. an interval annotated on a superclass axiom conditions on the whole inclusion.

A strict import makes none of these decisions: what it would have to decide is a
finding, which refuses the file.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

from ontology.dependencies import is_acyclic, parents_first, path
from ontology.owl_report import Finding, ImportReport
from ontology.printer import format_axiom, format_concept
from ontology.syntax import (
    And,
    Concept,
    ConceptName,
    Definition,
    Inclusion,
    Interval,
    Not,
    ProbabilisticInclusion,
    Top,
    concept_names_in,
)


@dataclass
class _Uses:
    """The "uses" graph of concepts (a concept -> the concepts its axioms mention)."""

    arcs: dict[str, set[str]] = field(default_factory=dict)

    def cycle_if_added(self, child: str, parents: Iterable[str]) -> list[str] | None:
        """The cycle that arcs child -> parents would close, or None."""
        for parent in sorted(parents):
            back = [child] if parent == child else path(self.arcs, parent, child)
            if back is not None:
                return [child, *back]
        return None

    def add(self, child: str, parents: Iterable[str]) -> None:
        self.arcs.setdefault(child, set()).update(parents)

    def order(self, names: Iterable[str]) -> dict[str, int]:
        """A parents-first rank of ``names`` and what they use."""
        return {name: rank for rank, name in enumerate(parents_first(self.arcs, names))}


@dataclass
class Shapes:
    report: ImportReport
    lenient: bool
    definitions: dict[str, list[Concept]] = field(default_factory=dict)
    equivalences: list[tuple[str, str]] = field(default_factory=list)
    superclasses: dict[str, list[Concept]] = field(default_factory=dict)
    disjoint_pairs: list[tuple[str, str]] = field(default_factory=list)
    subclass_intervals: dict[str, list[tuple[Concept, Interval]]] = field(default_factory=dict)
    conditionals: list[ProbabilisticInclusion] = field(default_factory=list)
    #: The classes with an interval annotated on themselves (a prior, or P(C | top)).
    with_prior: set[str] = field(default_factory=set)
    _settled: dict[str, list[Definition | Inclusion | ProbabilisticInclusion]] = field(
        default_factory=dict)

    # -- what the reader found -------------------------------------------------------------
    def definition(self, name: str, body: Concept) -> None:
        self.definitions.setdefault(name, []).append(body)

    def named_equivalence(self, name: str, other: str) -> None:
        if name != other:
            self.equivalences.append((name, other))

    def superclass(self, name: str, concept: Concept) -> None:
        found = self.superclasses.setdefault(name, [])
        if concept not in found:
            found.append(concept)

    def disjoint(self, first: str, second: str) -> None:
        self.disjoint_pairs.append((first, second))

    def subclass_interval(self, name: str, given: Concept, interval: Interval) -> None:
        self.subclass_intervals.setdefault(name, []).append((given, interval))

    def conditional(self, name: str, given: Concept, interval: Interval) -> None:
        self.conditionals.append(ProbabilisticInclusion(name, given, interval))

    def is_described(self, name: str) -> bool:
        """Whether ``name`` has a definition, an inclusion or a conditional, once
        ``axioms()`` has settled them."""
        return name in self._settled

    def takes_prior(self, name: str) -> bool:
        """Whether P(name) fits the settled axioms of ``name``: it has none, or only an
        inclusion under top (P(C | top) is a prior)."""
        return all(isinstance(a, Inclusion) and isinstance(a.superconcept, Top)
                   for a in self._settled.get(name, ()))

    # -- settling -----------------------------------------------------------------------
    def _finding(self, kind: str, example: str, change: str | None = None) -> None:
        self.report.add(Finding(kind, example, change))

    def axioms(self) -> list[Definition | Inclusion | ProbabilisticInclusion]:
        definitions = self._definitions()
        inclusions = self._inclusions(definitions)
        conditionals = [c for c in self.conditionals if self._conditional_fits(c, definitions,
                                                                               inclusions)]
        if self.lenient:
            uses = self._without_cycles(definitions, inclusions, conditionals)
            self._fold_disjointness(definitions, inclusions, uses)
        elif self.disjoint_pairs:
            raise AssertionError("a strict reader reports disjointness itself")
        axioms: list[Definition | Inclusion | ProbabilisticInclusion] = [
            Definition(n, b) for n, b in definitions.items()]
        for name, conjuncts in inclusions.items():
            superconcept = conjuncts[0] if len(conjuncts) == 1 else And(tuple(conjuncts))
            axioms.append(Inclusion(name, superconcept))
            axioms += self._subclass_interval(name, superconcept)
        for name, found in self.subclass_intervals.items():
            if name in inclusions:
                continue
            kind = ("interval on a superclass axiom that is left out" if name in self.superclasses
                    else "interval on a subclass axiom the ontology does not have "
                         "(cm:conditionedOn marks a conditional without one)")
            self._finding(kind, f"P({name} | {format_concept(found[0][0])})")
        axioms += conditionals
        for axiom in axioms:
            self._settled.setdefault(axiom.name, []).append(axiom)
        return axioms

    def _definitions(self) -> dict[str, Concept]:
        definitions: dict[str, Concept] = {}
        for name, bodies in self.definitions.items():
            chosen, *others = sorted(bodies, key=format_concept)  # RDF keeps no order
            definitions[name] = chosen
            for body in others:
                self._finding("second definition of a class", format_axiom(Definition(name, body)))
        for first, second in dict.fromkeys(_pair(a, b) for a, b in self.equivalences):
            pair = (first, second) if (first, second) in self.equivalences else (second, first)
            if not self.lenient:
                name, other = pair
                if name in definitions:
                    self._finding("second definition of a class", f"{name} equiv {other}")
                else:
                    definitions[name] = ConceptName(other)
                continue
            free = [(a, b) for a, b in (pair, pair[::-1]) if a not in definitions]
            if free:
                name, other = free[0]
                definitions[name] = ConceptName(other)
            else:
                self._finding("equivalence of two defined classes", f"{first} / {second}")
        return definitions

    def _inclusions(self, definitions: dict[str, Concept]) -> dict[str, list[Concept]]:
        inclusions: dict[str, list[Concept]] = {}
        for name, conjuncts in self.superclasses.items():
            if name in definitions:
                for conjunct in conjuncts:
                    self._finding("superclass of a defined class",
                                  f"{name} sub {format_concept(conjunct)}")
                continue
            kept = sorted((c for c in conjuncts if not isinstance(c, Top)), key=_conjunct_order)
            if not kept and self.lenient and name not in self.with_prior | set(
                    self.subclass_intervals):
                # "every A is a Thing" says nothing; without an interval it would leave
                # P(A | top) anything in [0, 1]: A is a primitive, with the default prior
                self._finding("superclass owl:Thing alone", name, "read as a primitive class")
                continue
            kept = kept or conjuncts[:1]
            if len(kept) > 1:
                self._finding("several superclasses of one class", name,
                              "combined with `and` into one inclusion" if self.lenient else None)
            inclusions[name] = kept
        return inclusions

    def _conditional_fits(self, conditional: ProbabilisticInclusion,
                          definitions: dict[str, Concept],
                          inclusions: dict[str, list[Concept]]) -> bool:
        """A conditional without a crisp inclusion needs a class with neither an inclusion
        nor a definition (strictly, validation says so; leniently, it is left out)."""
        if not self.lenient or (conditional.name not in definitions
                                and conditional.name not in inclusions):
            return True
        self._finding("conditional (cm:conditionedOn) of a class with an inclusion or a "
                      "definition", conditional.name)
        return False

    def _subclass_interval(self, name: str,
                           superconcept: Concept) -> list[ProbabilisticInclusion]:
        found = sorted(self.subclass_intervals.get(name, []),
                       key=lambda item: format_concept(item[0]))
        if not found:
            return []
        exact = [item for item in found if item[0] == superconcept]
        chosen = (exact or found)[0]
        for item in found:
            if item is not chosen:
                self._finding("second interval on the superclass axioms of one class",
                              f"P({name} | {format_concept(item[0])})")
        if not exact:
            if not self.lenient:
                self._finding("interval on a subclass axiom the ontology does not have "
                              "(cm:conditionedOn marks a conditional without one)",
                              f"P({name} | {format_concept(chosen[0])})")
                return []
            self._finding("interval on one of several superclass axioms",
                          f"P({name} | {format_concept(chosen[0])})",
                          "conditioned on the whole inclusion")
        return [ProbabilisticInclusion(name, superconcept, chosen[1])]

    def _without_cycles(self, definitions: dict[str, Concept],
                        inclusions: dict[str, list[Concept]],
                        conditionals: list[ProbabilisticInclusion]) -> _Uses:
        """Leave out, in place, every axiom (or superclass conjunct) that closes a cycle.

        Most files have none: that is checked at once, in linear time, before the arc by
        arc search that names each cycle."""
        everything = _Uses()
        bodies = [*definitions.items(), *((n, And(tuple(c))) for n, c in inclusions.items()),
                  *((c.name, c.given) for c in conditionals)]
        for name, body in bodies:
            everything.add(name, concept_names_in(body))
        if is_acyclic(everything.arcs):
            return everything
        uses = _Uses()
        for name in sorted(definitions):
            cycle = uses.cycle_if_added(name, concept_names_in(definitions[name]))
            if cycle is None:
                uses.add(name, concept_names_in(definitions[name]))
            else:
                self._cycle(format_axiom(Definition(name, definitions.pop(name))), cycle)
        for name in sorted(inclusions):
            kept = []
            for conjunct in inclusions[name]:
                cycle = uses.cycle_if_added(name, concept_names_in(conjunct))
                if cycle is None:
                    uses.add(name, concept_names_in(conjunct))
                    kept.append(conjunct)
                else:
                    self._cycle(f"{name} sub {format_concept(conjunct)}", cycle)
            if kept:
                inclusions[name] = kept
            else:
                del inclusions[name]
        for conditional in list(conditionals):
            cycle = uses.cycle_if_added(conditional.name, concept_names_in(conditional.given))
            if cycle is None:
                uses.add(conditional.name, concept_names_in(conditional.given))
            else:
                conditionals.remove(conditional)
                self._cycle(format_axiom(conditional), cycle)
        return uses

    def _cycle(self, axiom: str, cycle: list[str]) -> None:
        self._finding("axiom that would make a cycle", f"{axiom} ({' -> '.join(cycle)})")

    def _fold_disjointness(self, definitions: dict[str, Concept],
                           inclusions: dict[str, list[Concept]], uses: _Uses) -> None:
        """Rule 5 of the module docstring. Folding into the later class adds an arc that
        follows the parents-first order, so it needs no search; the few folds into the
        earlier class come after, each checked for the cycle it could close."""
        pairs = list(dict.fromkeys(_pair(a, b) for a, b in self.disjoint_pairs))
        rank = uses.order({n for pair in pairs for n in pair} | set(uses.arcs))

        def holds(name: str) -> bool:
            return name in inclusions and name not in definitions

        against_order = []
        for first, second in pairs:
            if first == second:
                self._finding("class disjoint with itself", first)
                continue
            earlier, later = sorted((first, second), key=rank.__getitem__)
            if holds(later):
                self._fold(later, earlier, inclusions, uses)
            else:
                against_order.append((earlier, later))
        for earlier, later in against_order:
            example = " / ".join(sorted((earlier, later)))
            if not holds(earlier):
                kind = "disjoint classes, neither with an inclusion to fold it into"
                self._finding(kind, example)
            elif uses.cycle_if_added(earlier, [later]) is not None:
                self._finding("disjoint classes that a fold would make a cycle", example)
            else:
                self._fold(earlier, later, inclusions, uses)

    def _fold(self, holder: str, other: str, inclusions: dict[str, list[Concept]],
              uses: _Uses) -> None:
        negation = Not(ConceptName(other))
        if negation not in inclusions[holder]:
            uses.add(holder, [other])
            inclusions[holder].append(negation)
        self._finding("disjoint classes", " / ".join(sorted((holder, other))),
                      "folded into an inclusion (A sub ... and not B)")


def _pair(first: str, second: str) -> tuple[str, str]:
    """A pair of names in one order, whatever order it was found in."""
    return (first, second) if first <= second else (second, first)


def _conjunct_order(concept: Concept) -> tuple[bool, str]:
    """Named superclasses first, then the others by their text: RDF keeps no order."""
    return (not isinstance(concept, ConceptName), format_concept(concept))

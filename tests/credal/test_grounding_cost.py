"""The bounds of a grounding's cost (credal.grounding.cost) against the compiler itself.

Oracle: compiling the template and counting the nodes the compiler created and how deep
its evaluation went (the longest stack of expressions being evaluated). The bound must
never be below either, for any ontology, query expression and shape of the evidence.
"""

from __future__ import annotations

import threading

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from credal.classify import classification_cost, classify, with_query_concepts
from credal.grounding import MAX_GROUNDING_DEPTH, Grounder, GroundingError, GroundingOptions
from credal.grounding.compiler import _Compiler
from credal.objects import ObjectEvidence
from ontology import DEFAULT_ONTOLOGY_PATH, default_ontology, parse, parse_concept
from tests.support.ontology_strategies import concepts
from tests.support.small_ontologies import GATES

CONCEPT_NAMES = ("Environment", "Object", "Lamp", "Bulb", "Lit", "Cosy", "Bare", "Odd")
ROLES = ("r", "s")
BASE = GATES.replace("role r", "role r, s") + "P(s) in [0.1, 0.9]\n"

evidence_classes = st.lists(
    st.tuples(st.sampled_from(["Lamp", "Bulb"]), st.booleans(), st.integers(1, 3)),
    min_size=0, max_size=4,
)


def _objects(classes: list[tuple[str, bool, int]]) -> list[ObjectEvidence]:
    return [ObjectEvidence(label, (1.0 + k, 2.0 + k) if soft else None)
            for k, (label, soft, size) in enumerate(classes) for _ in range(size)]


class _Measured(_Compiler):
    """The compiler, recording how many expressions it was evaluating at once."""

    deepest = 0

    def value(self, concept, individual):  # noqa: ANN001, ANN201 - the compiler's own
        self.deepest = max(self.deepest, len(self.in_progress) + 1)
        return super().value(concept, individual)


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(query=concepts(CONCEPT_NAMES, ROLES, max_depth=4), classes=evidence_classes,
       simplify=st.booleans(), self_pairs=st.booleans(), lift=st.booleans())
def test_the_bound_is_never_below_what_the_compiler_builds(query, classes, simplify,
                                                           self_pairs, lift) -> None:
    ontology, _ = with_query_concepts(parse(BASE), {"q": query})
    grounder = Grounder(ontology, GroundingOptions(self_pairs=self_pairs))
    evidence = grounder.classes(_objects(classes), lift=lift)
    shape = tuple(c.shape for c in evidence)
    compiler = _Measured(grounder.vocabulary, shape, simplify)
    template = compiler.template()
    cost = grounder.cost(evidence)
    assert cost.nodes >= len(compiler.nodes) >= len(template.nodes)
    assert cost.depth >= compiler.deepest


def test_the_bound_is_within_a_small_factor_on_the_bundled_ontology() -> None:
    """Loose enough to be safe, tight enough to be a useful limit: within 5x of the
    unsimplified compilation for ordinary places."""
    ontology = default_ontology()
    grounder = Grounder(ontology)
    for objects in ({"Chair": 2, "Table": 1, "Monitor": 1},
                    {"Door": 1, "Sign": 1, "Extinguisher": 1, "Switchbox": 1},
                    [ObjectEvidence("Chair", (1.0 + k / 10, 4.0)) for k in range(20)]):
        evidence = grounder.classes(objects)
        compiler = _Compiler(grounder.vocabulary, tuple(c.shape for c in evidence), False)
        compiler.template()
        assert len(compiler.nodes) <= grounder.cost(evidence).nodes <= 5 * len(compiler.nodes)


def test_query_concepts_are_costed_like_the_grounding_that_answers_them() -> None:
    ontology = default_ontology()
    objects = {"Chair": 2, "Table": 1}
    plain = classification_cost(ontology, objects)
    deeper = classification_cost(ontology, objects,
                                 {"q": parse_concept("not some near." * 8 + "Office")})
    assert deeper.nodes > plain.nodes and deeper.depth >= plain.depth + 16
    place = classification_cost(ontology, objects, {"q": parse_concept("Office")})
    assert place == plain  # a place concept name is read off the ontology's own grounding


def _chain(length: int) -> str:
    """The bundled ontology plus a place concept defined through ``length`` concepts, each
    defined by the next: far deeper than any one expression may be."""
    names = [f"Step{k}" for k in range(length + 1)]
    lines = [DEFAULT_ONTOLOGY_PATH.read_text(encoding="utf-8"),
             f"concept Chained, {', '.join(names)}", f"P({names[-1]}) in [0.2, 0.8]",
             "Chained equiv Environment and Step0"]
    lines += [f"{a} equiv not {b}" for a, b in zip(names, names[1:], strict=False)]
    return "\n".join(lines) + "\n"


def _in_a_thread(run):  # noqa: ANN001, ANN202 - a callable and its result or error
    """A fresh thread's stack, as a server's worker threads have."""
    outcome: dict[str, object] = {}

    def target() -> None:
        try:
            outcome["value"] = run()
        except Exception as error:  # noqa: BLE001 - handed back to the test
            outcome["error"] = error

    thread = threading.Thread(target=target)
    thread.start()
    thread.join()
    if "error" in outcome:
        raise outcome["error"]  # type: ignore[misc]
    return outcome["value"]


def test_definitions_nested_deeper_than_the_compiler_follows_are_refused_not_a_crash() -> None:
    within = parse(_chain(MAX_GROUNDING_DEPTH // 2 - 4))
    result = _in_a_thread(lambda: classify(within, {"Chair": 1}))
    assert "Chained" in result.intervals
    beyond = parse(_chain(400))  # 800 levels: a RecursionError without the check
    with pytest.raises(GroundingError, match=rf"nests 80[0-9] concept expressions .* at most "
                                             rf"{MAX_GROUNDING_DEPTH}"):
        _in_a_thread(lambda: classify(beyond, {"Chair": 1}))

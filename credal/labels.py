"""The labels a region can have: the most specific place concepts of the ontology.

A region's Dirichlet needs labels that exclude each other; the place concepts do not
(every Office is a Room), so the labels are the ontology's region labels: declared in
its file (``region labels ...``) or, by default, the leaves of the told hierarchy under
the place root (Office, Classroom, Hallway in the bundled ontology); an inner concept is
no label of its own. ``label_intervals`` classifies the labels of one place. Why:
docs/design.md §5.1.
"""

from __future__ import annotations

from functools import lru_cache

from credal.classify import Classification, classify_concepts
from credal.grounding import GroundingOptions, Objects
from ontology.grounding import place_leaves, require_classifiable
from ontology.model import Ontology
from ontology.syntax import Concept, ConceptName

__all__ = ["label_intervals", "region_labels"]


def region_labels(ontology: Ontology, root: str | None = None) -> dict[str, Concept]:
    """The region labels and the concept each one means: the ontology's own (declared
    with ``region labels``, or the place concepts with no place concept under them, in the
    ontology's order), or with ``root`` the leaves under that root (module docstring).
    ``NotClassifiableError`` when the ontology has no region labels to take."""
    return dict(_labels(ontology, root))


@lru_cache(maxsize=32)
def _labels(ontology: Ontology, root: str | None) -> tuple[tuple[str, Concept], ...]:
    names = place_leaves(ontology, root) if root else require_classifiable(ontology).region_labels
    return tuple((c, ConceptName(c)) for c in names)


def label_intervals(
    ontology: Ontology,
    objects: Objects,
    options: GroundingOptions | None = None,
    engine: str = "l2u",
) -> Classification:
    """[lower, upper] of P(label(x) | objects) for every region label of the ontology,
    keyed by label (``credal.classify.classify_concepts``, so repeated calls reuse one
    compiled network)."""
    options = options or GroundingOptions()
    return classify_concepts(ontology, objects, region_labels(ontology, options.place_root),
                             options, engine)

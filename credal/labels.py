"""The labels a region can have: the most specific place concepts of the ontology.

A region's Dirichlet (DESIGN.md section 5) puts its mass on labels that exclude each
other: a region is one of them. The place concepts of an ontology do not: Office and
Classroom are defined inside Room, so P(Room) >= P(Office) for every place, and a map
labelled by all the concepts calls every office a Room. A region's label is therefore
its most specific place concept, and the labels are the leaves of the told hierarchy
under the place root (for the bundled ontology Office, Classroom, Hallway).

An inner concept P (Room) is not a label of its own. Its residual "a P of no more
specific kind", R = P ⊓ ¬C1 ⊓ ... ⊓ ¬Cn, would be exclusive, but the engine cannot
identify it:

* under L2U the residual's AND node sees its parents as independent, so
  upper(R) = upper(P) · Π (1 - lower(Ci)); the classifier's lower bounds are about 0
  for every place concept (contains(x, o) is not observed), so upper(R) ≈ upper(P) >=
  upper(Office) for every office and R wins every office and classroom;
* interval arithmetic on the place intervals (the Ci are disjoint and inside P) gives
  the Fréchet bounds [max(0, l_P - Σ u_Ci), u_P - Σ l_Ci], again [0, u_P] when the
  lower bounds are 0: the same failure;
* exact inference (``credal.inference.elimination``) accounts for the dependence, but
  the map classifies with L2U, whose cost does not grow with the number of objects.

With leaves only, the labels exclude each other (siblings must do so by their own
definitions, as Office/Classroom and Room/Hallway do in the bundled ontology) but need
not cover every place: a plain room is none of them. The map conditions the intervals
on "one of the labels" (``mapping.dirichlet``), so such a place gets the label it
resembles most. The root itself (Environment) is observed true for every place and is
no label. ``label_intervals`` classifies the labels of one place.
"""

from __future__ import annotations

from functools import lru_cache

from credal.classify import Classification, classify_concepts
from credal.grounding import GroundingOptions, Objects
from ontology.model import Ontology
from ontology.syntax import Concept, ConceptName

__all__ = ["label_intervals", "region_labels"]


def region_labels(
    ontology: Ontology, root: str = GroundingOptions.place_root
) -> dict[str, Concept]:
    """The region labels under ``root`` (the place concepts with no place concept under
    them, in the ontology's order) and the concept each one means (module docstring)."""
    return dict(_labels(ontology, root))


@lru_cache(maxsize=32)
def _labels(ontology: Ontology, root: str) -> tuple[tuple[str, Concept], ...]:
    places = [c for c in ontology.concepts_under(root) if c != root]
    inner = {p for c in places for p in ontology.told_superconcepts(c)}
    return tuple((c, ConceptName(c)) for c in places if c not in inner)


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

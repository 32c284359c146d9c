"""The ``cm:`` annotation vocabulary that carries CRALC intervals through OWL 2, and IRI rules.

OWL has no probabilities, so intervals travel as annotations: a crisp OWL tool (Protégé, a
reasoner) reads the ontology's classes and axioms and ignores them, while CredalMap reads
them back losslessly. docs/owl-annotations.md explains the vocabulary to Protégé users.
"""

from __future__ import annotations

from rdflib import URIRef

VOCABULARY = "https://credalmap.org/vocab#"
"""Namespace of the CredalMap terms, bound to the prefix ``cm``."""

LOWER = URIRef(VOCABULARY + "lower")
"""Lower end of an interval (annotation on a class, a property or an owl:Axiom node)."""

UPPER = URIRef(VOCABULARY + "upper")
"""Upper end of an interval."""

CONDITIONED_ON = URIRef(VOCABULARY + "conditionedOn")
"""``owl:annotatedProperty`` of P(C | D) when the ontology has no crisp C ⊑ D to annotate."""

TYPE_CONCEPT = URIRef(VOCABULARY + "typeConcept")
"""One of the concepts that an individual type instantiates."""

INDIVIDUAL_TYPE = URIRef(VOCABULARY + "IndividualType")
"""Class of the named individuals that stand for CRALC type declarations."""

PLACE_ROOT = URIRef(VOCABULARY + "placeRoot")
"""On the owl:Ontology: the class every place is (``place root C``)."""

OBJECT_ROOT = URIRef(VOCABULARY + "objectRoot")
"""On the owl:Ontology: the class every detected object is (``object root C``)."""

DETECTOR_LABEL = URIRef(VOCABULARY + "detectorLabel")
"""On the owl:Ontology, once per label: a class the detector reports (``detector labels``)."""

REGION_LABEL = URIRef(VOCABULARY + "regionLabel")
"""On the owl:Ontology, once per label: a label of a map's regions (``region labels``)."""

DETECTION_SETS_FALSE = URIRef(VOCABULARY + "detectionSetsFalse")
"""What a detection sets false: on the owl:Ontology for every label (``detection sets
false ...``), on a label's class for that label (``detection of L sets false ...``). Its
values are classes, or OTHER_LABELS, or NO_LABEL."""

DETECTION_KEEPS = URIRef(VOCABULARY + "detectionKeeps")
"""With OTHER_LABELS, a label that is not set false (``other labels except L``)."""

OTHER_LABELS = URIRef(VOCABULARY + "otherLabels")
"""Value of DETECTION_SETS_FALSE: every detector label but the one detected."""

NO_LABEL = URIRef(VOCABULARY + "noLabel")
"""Value of DETECTION_SETS_FALSE: nothing (``sets false nothing``)."""

GROUNDING_PROPERTIES = (PLACE_ROOT, OBJECT_ROOT, DETECTOR_LABEL, REGION_LABEL,
                        DETECTION_SETS_FALSE, DETECTION_KEEPS)

ANNOTATION_PROPERTIES = (LOWER, UPPER, CONDITIONED_ON, TYPE_CONCEPT, *GROUNDING_PROPERTIES)
VOCABULARY_CLASSES = (INDIVIDUAL_TYPE,)

DEFAULT_ONTOLOGY_BASE = "https://credalmap.org/ontology/"

TYPE_INDIVIDUAL_PREFIX = "type-"
"""Local names of type individuals start with this; a ``-`` cannot occur in a CRALC name, so a
type individual never shares an IRI with a class or a property of the same name."""


def ontology_iri(iri: str | None, stem: str) -> str:
    """The owl:Ontology IRI: ``iri`` without a trailing ``#``, or the default one for ``stem``.

    The trailing ``#`` goes because the namespace adds it back: owlready2 would otherwise
    write two owl:Ontology headers (``x`` and ``x#``) for one ontology.
    """
    chosen = iri if iri is not None else DEFAULT_ONTOLOGY_BASE + stem
    return chosen.removesuffix("#")


def namespace_of(ontology: str) -> str:
    """Namespace of the names of an ontology: its IRI plus ``#`` unless it already ends in ``/``."""
    return ontology if ontology.endswith(("#", "/")) else ontology + "#"

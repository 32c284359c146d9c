"""The simulator furnished from an ontology: every place it draws satisfies the definition
of its own label, read by a small closed-world evaluator written here (the place holds
exactly the drawn objects, every object is near every other), on the bundled ontologies
and on one with other role and root names."""

from __future__ import annotations

import numpy as np
import pytest

import ontology
from mapping.errors import MapInputError
from mapping.simulation.ontology_furnishing import furnisher_of, settings_of
from mapping.simulator import simulate_tour
from ontology.grounding import NotClassifiableError
from ontology.model import Ontology
from ontology.syntax import And, Bottom, Concept, ConceptName, Exists, Forall, Not, Or, Top
from tests.support import ROOT

DATA = ontology.DEFAULT_ONTOLOGY_PATH.parent
#: The benchmark's held-out ontology: an inner concept needed, an `only` restriction.
HOSPITAL = ROOT / "benchmarks" / "data" / "hospital.cralc"
#: Other names for everything: the furnisher may rely on no name of the bundled files.
SHOP = """
concept Item, Zone, Shelf, Till, Crate, Fruit, Bread, Aisle, Checkout, Storeroom, Bakery
role stocks
P(Item) in [0.2, 0.8]
P(Zone) in [0.2, 0.8]
P(stocks) in [0.2, 0.8]
Shelf sub Item
P(Shelf | Item) in [0.2, 0.8]
Till sub Item
P(Till | Item) in [0.1, 0.3]
Crate sub Item
P(Crate | Item) in [0.2, 0.8]
Fruit sub Item
P(Fruit | Item) in [0.6, 0.9]
Bread sub Item
P(Bread | Item) in [0.2, 0.8]
Aisle equiv Zone and some stocks.Shelf and not some stocks.Till and not some stocks.Crate
Checkout equiv Zone and some stocks.Till and not some stocks.Crate
Storeroom equiv Zone and some stocks.Crate and not some stocks.Till and not some stocks.Bread
Bakery equiv Zone and some stocks.Bread and some stocks.Shelf and not some stocks.Till
    and not some stocks.Crate and not some stocks.Fruit
place root Zone
object root Item
region labels Checkout, Storeroom, Bakery, Aisle
"""


def ontologies() -> list[tuple[str, Ontology]]:
    return [("indoor", ontology.default_ontology()),
            ("home", ontology.parse((DATA / "home.cralc").read_text(), "home.cralc")),
            ("shop", ontology.parse(SHOP, "<shop>")),
            ("hospital", ontology.parse(HOSPITAL.read_text(), str(HOSPITAL)))]


def holds(o: Ontology, concept: Concept, objects: list[str], place: bool,
          me: str | None = None) -> bool:
    """Whether ``concept`` is true of the place (``place``) or of the object ``me``."""
    match concept:
        case Top():
            return True
        case Bottom():
            return False
        case And(operands=parts):
            return all(holds(o, p, objects, place, me) for p in parts)
        case Or(operands=parts):
            return any(holds(o, p, objects, place, me) for p in parts)
        case Not(operand=inner):
            return not holds(o, inner, objects, place, me)
        case Exists(filler=filler):
            others = objects if place else [x for x in objects if x is not me]
            return any(holds(o, filler, objects, False, x) for x in others)
        case Forall(filler=filler):
            others = objects if place else [x for x in objects if x is not me]
            return all(holds(o, filler, objects, False, x) for x in others)
        case ConceptName(name=name):
            if name in o.definitions:
                return holds(o, o.definitions[name].body, objects, place, me)
            if place:
                return name == o.grounding.place_root
            assert me is not None
            return name == me.split("#")[0] or name in o.told_superconcepts(me.split("#")[0])
    raise AssertionError(concept)


@pytest.mark.parametrize(("name", "onto"), ontologies(), ids=lambda v: v if
                         isinstance(v, str) else "")
def test_every_drawn_place_is_what_its_label_defines(name: str, onto: Ontology) -> None:
    furnisher = furnisher_of(onto)
    rng = np.random.default_rng(7)
    labels = onto.grounding.region_labels
    assert [label for label, _ in furnisher.contents] == list(labels)
    for label in labels:
        for _ in range(40):
            counts = furnisher(label, rng)
            assert set(counts) <= set(onto.grounding.detector_labels)
            objects = [f"{c}#{k}" for c, n in counts.items() for k in range(n)]
            body = onto.definitions[label].body
            assert holds(onto, body, objects, place=True), (name, label, counts)


def test_a_tour_of_another_ontology_uses_its_names_only() -> None:
    shop = ontology.parse(SHOP, "<shop>")
    tour = simulate_tour(3, settings_of(shop, corridor="Aisle"))
    assert tour.labels == ("Checkout", "Storeroom", "Bakery", "Aisle")
    assert {p.label for p in tour.places} == set(tour.labels)
    seen = {c for frame in tour.frames for c in frame.objects}
    assert seen <= set(shop.grounding.detector_labels) and "Shelf" in seen


def test_unusable_settings_are_refused() -> None:
    shop = ontology.parse(SHOP, "<shop>")
    with pytest.raises(MapInputError, match="corridor 'Hall' is not a region label"):
        settings_of(shop, corridor="Hall")
    rootless = ontology.parse("concept A\nP(A) in [0.2, 0.8]", "<rootless>")
    with pytest.raises(NotClassifiableError, match="place root is declared"):
        furnisher_of(rootless)


def test_the_ring_of_an_ontology_is_written_as_a_dataset(tmp_path, capsys) -> None:
    from mapping.dataset import read_info
    from mapping.simulation.__main__ import main

    folder = tmp_path / "home-tour"
    assert main(["ring", "0", str(folder), "--ontology", str(DATA / "home.cralc")]) == 0
    assert "frames of ring seed 0" in capsys.readouterr().out
    assert read_info(folder).labels == ("Kitchen", "Bathroom", "Bedroom", "LivingRoom",
                                        "Hallway")
    with pytest.raises(SystemExit):
        main(["ring", "0", str(tmp_path / "x"), "--ontology", str(DATA / "home.cralc"),
              "--corridor", "Hall"])
    assert "corridor 'Hall' is not a region label" in capsys.readouterr().err

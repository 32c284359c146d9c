"""Writes the OWL fixtures of this folder: files laid out as Protégé (the OWL API) and
hand-editing ontology engineers write them, with what real OWL ontologies have and CRALC
cannot say. Written for these tests; run ``python -m tests.ontology.data.owl.generate`` after
changing it (a test checks that the files are in step).

- ``pizzeria.owl`` (RDF/XML): a pizza-shop ontology of about 130 classes: toppings by
  category, 30 named pizzas with existential and closure axioms (several
  ``rdfs:subClassOf`` per class), pairwise ``owl:disjointWith`` between siblings and
  ``owl:AllDisjointClasses``, defined classes (one with a cardinality, one with a data
  restriction, one an enumeration of individuals), a value partition, individuals,
  a data property, property characteristics, inverses and hierarchies, annotations.
- ``robots/`` (Turtle and RDF/XML): a robotics ontology in four files. ``robot-core.ttl``
  imports ``robot-parts`` (found by file name), ``robot-positions`` (found through
  ``catalog-v001.xml``), ``robot-tasks`` (found by the ontology IRI in a file named
  otherwise) and an upper ontology that is not there; its classes live in several
  namespaces, two of which have a ``Device``.
- ``constructs.ttl``: one of each rarer OWL 2 construct (self restrictions, inverse
  restrictions, qualified cardinalities, nominals, property chains, keys, general class
  axioms, negative property assertions, datatype definitions, disjoint unions).
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import escape

HERE = Path(__file__).parent

# ---------------------------------------------------------------------------
# pizzeria.owl
# ---------------------------------------------------------------------------

TOPPINGS = {
    "CheeseTopping": ["Mozzarella", "Parmesan", "Gorgonzola", "GoatCheese", "Ricotta",
                      "Fontina", "Cheddar", "Pecorino"],
    "MeatTopping": ["Ham", "Salami", "Pepperoni", "Chicken", "Bacon", "Chorizo", "Prosciutto",
                    "Sausage"],
    "FishTopping": ["Anchovy", "Tuna", "Prawn", "Mussel", "Salmon"],
    "VegetableTopping": ["Tomato", "Onion", "Mushroom", "Olive", "Artichoke", "Spinach",
                         "Rocket", "Aubergine", "Courgette", "Garlic", "Caper", "SweetCorn",
                         "Pepper"],
    "PepperTopping": ["GreenPepper", "RedPepper", "Jalapeno"],
    "FruitTopping": ["Pineapple", "Fig", "Pear", "Sultana"],
    "HerbTopping": ["Basil", "Oregano", "Rosemary", "Thyme"],
    "NutTopping": ["PineKernel", "Walnut"],
    "SauceTopping": ["TomatoSauce", "Pesto", "BarbecueSauce", "GarlicOil"],
    "SpiceTopping": ["Chilli", "Paprika", "CajunSpice"],
}
HOT = {"Jalapeno", "Chilli", "Pepperoni", "Chorizo", "CajunSpice"}
BASES = ["ThinBase", "DeepPanBase", "StuffedCrustBase", "GlutenFreeBase"]

PIZZAS = {
    "Margherita": ["Mozzarella", "Tomato", "Basil"],
    "Marinara": ["Tomato", "Garlic", "Oregano"],
    "Napoletana": ["Mozzarella", "Tomato", "Anchovy", "Caper", "Olive"],
    "QuattroFormaggi": ["Mozzarella", "Parmesan", "Gorgonzola", "Fontina"],
    "Capricciosa": ["Mozzarella", "Tomato", "Ham", "Mushroom", "Artichoke", "Olive"],
    "Diavola": ["Mozzarella", "Tomato", "Pepperoni", "Chilli"],
    "Hawaiian": ["Mozzarella", "Tomato", "Ham", "Pineapple"],
    "Vegetariana": ["Mozzarella", "Tomato", "Aubergine", "Courgette", "GreenPepper"],
    "Funghi": ["Mozzarella", "Tomato", "Mushroom"],
    "ProsciuttoFunghi": ["Mozzarella", "Tomato", "Prosciutto", "Mushroom"],
    "Boscaiola": ["Mozzarella", "Mushroom", "Sausage"],
    "Siciliana": ["Tomato", "Anchovy", "Olive", "Caper", "Pecorino"],
    "Pescatora": ["Tomato", "Prawn", "Mussel", "Garlic"],
    "Tonno": ["Mozzarella", "Tomato", "Tuna", "Onion"],
    "Primavera": ["Mozzarella", "Rocket", "Tomato", "Parmesan"],
    "Ortolana": ["Mozzarella", "Spinach", "Aubergine", "RedPepper"],
    "Rustica": ["Mozzarella", "Bacon", "Onion", "Rosemary"],
    "Bianca": ["Mozzarella", "Ricotta", "GarlicOil"],
    "Contadina": ["Mozzarella", "Sausage", "Mushroom", "Olive"],
    "Amatriciana": ["Tomato", "Bacon", "Onion", "Pecorino"],
    "Bufalina": ["Mozzarella", "Tomato", "Basil", "Olive"],
    "Carbonara": ["Mozzarella", "Bacon", "Parmesan"],
    "Parmigiana": ["Mozzarella", "Tomato", "Aubergine", "Parmesan"],
    "Pugliese": ["Mozzarella", "Tomato", "Onion", "Oregano"],
    "Romana": ["Mozzarella", "Tomato", "Anchovy", "Oregano"],
    "Valtellina": ["Mozzarella", "Fontina", "Rocket", "Walnut"],
    "Salsiccia": ["Mozzarella", "Tomato", "Sausage", "Fig"],
    "Tirolese": ["Mozzarella", "Prosciutto", "Pear", "Gorgonzola"],
    "Messicana": ["Mozzarella", "Tomato", "Chorizo", "Jalapeno", "SweetCorn"],
    "Texana": ["Mozzarella", "BarbecueSauce", "Chicken", "Onion", "CajunSpice"],
}
ITALIAN = {"Margherita", "Marinara", "Napoletana", "QuattroFormaggi", "Capricciosa",
           "Siciliana", "Amatriciana", "Romana"}
DEEP_PAN = {"Hawaiian", "Texana", "Messicana"}
COUNTRIES = ["Italy", "France", "Germany", "England", "America"]


class RdfXml:
    """RDF/XML as the OWL API writes it: declarations grouped by kind under comments,
    ``rdf:about`` with full IRIs, nested restrictions, collections as parseType."""

    def __init__(self, base: str) -> None:
        self.base = base
        self.lines: list[str] = []

    def iri(self, name: str) -> str:
        return name if ":" in name and "//" in name else f"{self.base}#{name}"

    def add(self, text: str, depth: int = 1) -> None:
        self.lines.extend("    " * depth + line for line in text.splitlines())

    def restriction(self, prop: str, kind: str, value: str, depth: int) -> str:
        pad = "    " * depth
        inner = (f'{pad}    <owl:{kind} rdf:resource="{self.iri(value)}"/>'
                 if not value.lstrip().startswith("<") else
                 f"{pad}    <owl:{kind}>\n{value}\n{pad}    </owl:{kind}>")
        return (f"{pad}<owl:Restriction>\n"
                f'{pad}    <owl:onProperty rdf:resource="{self.iri(prop)}"/>\n'
                f"{inner}\n{pad}</owl:Restriction>")

    def collection(self, kind: str, names: list[str], depth: int) -> str:
        pad = "    " * depth
        items = "\n".join(f'{pad}        <rdf:Description rdf:about="{self.iri(n)}"/>'
                          for n in names)
        return (f"{pad}<owl:Class>\n{pad}    <owl:{kind} rdf:parseType=\"Collection\">\n"
                f"{items}\n{pad}    </owl:{kind}>\n{pad}</owl:Class>")

    def text(self, header: str) -> str:
        return header + "\n".join(self.lines) + "\n</rdf:RDF>\n"


def pizzeria() -> str:
    base = "http://example.org/pizzeria"
    out = RdfXml(base)
    header = f"""<?xml version="1.0"?>
<rdf:RDF xmlns="{base}#"
     xml:base="{base}"
     xmlns:dc="http://purl.org/dc/elements/1.1/"
     xmlns:owl="http://www.w3.org/2002/07/owl#"
     xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#"
     xmlns:xml="http://www.w3.org/XML/1998/namespace"
     xmlns:xsd="http://www.w3.org/2001/XMLSchema#"
     xmlns:rdfs="http://www.w3.org/2000/01/rdf-schema#"
     xmlns:skos="http://www.w3.org/2004/02/skos/core#">
    <owl:Ontology rdf:about="{base}">
        <owl:versionInfo>2.1</owl:versionInfo>
        <dc:description xml:lang="en">A pizza shop: its pizzas, their toppings and bases.</dc:description>
        <rdfs:comment>Fixture for the CredalMap OWL import tests.</rdfs:comment>
    </owl:Ontology>

"""
    out.add("<!-- Annotation properties -->\n"
            '<owl:AnnotationProperty rdf:about="http://www.w3.org/2004/02/skos/core#prefLabel"/>\n'
            '<owl:AnnotationProperty rdf:about="http://purl.org/dc/elements/1.1/description"/>\n')
    out.add("<!-- Object Properties -->")
    properties = [
        ("hasIngredient", ["<owl:inverseOf rdf:resource=\"#isIngredientOf\"/>",
                           '<rdf:type rdf:resource="http://www.w3.org/2002/07/owl#TransitiveProperty"/>']),
        ("isIngredientOf", ['<rdf:type rdf:resource="http://www.w3.org/2002/07/owl#TransitiveProperty"/>']),
        ("hasTopping", [f'<rdfs:subPropertyOf rdf:resource="{base}#hasIngredient"/>',
                        '<owl:inverseOf rdf:resource="#isToppingOf"/>',
                        f'<rdfs:domain rdf:resource="{base}#Pizza"/>',
                        f'<rdfs:range rdf:resource="{base}#Topping"/>']),
        ("isToppingOf", [f'<rdfs:subPropertyOf rdf:resource="{base}#isIngredientOf"/>']),
        ("hasBase", [f'<rdfs:subPropertyOf rdf:resource="{base}#hasIngredient"/>',
                     '<owl:inverseOf rdf:resource="#isBaseOf"/>',
                     '<rdf:type rdf:resource="http://www.w3.org/2002/07/owl#FunctionalProperty"/>',
                     f'<rdfs:domain rdf:resource="{base}#Pizza"/>',
                     f'<rdfs:range rdf:resource="{base}#PizzaBase"/>']),
        ("isBaseOf", ['<rdf:type rdf:resource="http://www.w3.org/2002/07/owl#InverseFunctionalProperty"/>']),
        ("hasHeat", ['<rdf:type rdf:resource="http://www.w3.org/2002/07/owl#FunctionalProperty"/>',
                     f'<rdfs:range rdf:resource="{base}#Heat"/>']),
        ("hasCountryOfOrigin", []),
    ]
    for name, body in properties:
        out.add(f'<owl:ObjectProperty rdf:about="{base}#{name}">')
        for line in body:
            out.add(line, 2)
        out.add("</owl:ObjectProperty>\n")
    out.add("<!-- Data properties -->")
    out.add(f'<owl:DatatypeProperty rdf:about="{base}#hasCalories">\n'
            '    <rdf:type rdf:resource="http://www.w3.org/2002/07/owl#FunctionalProperty"/>\n'
            f'    <rdfs:domain rdf:resource="{base}#Pizza"/>\n'
            '    <rdfs:range rdf:resource="http://www.w3.org/2001/XMLSchema#integer"/>\n'
            "</owl:DatatypeProperty>\n")
    out.add("<!-- Classes -->")

    def klass(name: str, body: list[str], label: str | None = None) -> None:
        out.add(f'<owl:Class rdf:about="{base}#{name}">')
        for piece in body:
            out.add(piece, 2)
        if label:
            out.add(f'<rdfs:label xml:lang="en">{escape(label)}</rdfs:label>', 2)
        out.add("</owl:Class>\n")

    def sub(parent: str) -> str:
        return f'<rdfs:subClassOf rdf:resource="{base}#{parent}"/>'

    def sub_expression(expression: str) -> str:
        return f"<rdfs:subClassOf>\n{expression}\n</rdfs:subClassOf>"

    def disjoint(names: list[str], owner: str) -> list[str]:
        return [f'<owl:disjointWith rdf:resource="{base}#{n}"/>' for n in names if n != owner]

    klass("Food", [], "food")
    for top in ("Pizza", "PizzaBase", "Topping"):
        others = [n for n in ("Pizza", "PizzaBase", "Topping") if n != top]
        klass(top, [sub("Food"), *disjoint(others, top)], top.lower())
    for base_name in BASES:
        klass(base_name, [sub("PizzaBase")])
    categories = [c for c in TOPPINGS if c != "PepperTopping"]
    for category in categories:
        klass(category, [sub("Topping"), *disjoint(categories, category)])
    klass("PepperTopping", [sub("VegetableTopping")])
    for category, names in TOPPINGS.items():
        leaves = [n + "Topping" for n in names if n != "Pepper"]
        for leaf in leaves:
            body = [sub(category), *disjoint(leaves, leaf)]
            heat = "Hot" if leaf[:-len("Topping")] in HOT else "Mild"
            body.append(sub_expression(out.restriction("hasHeat", "someValuesFrom", heat, 1)))
            klass(leaf, body, leaf[:-len("Topping")].lower())
    klass("ValuePartition", [])
    klass("Heat", [sub("ValuePartition"), "<owl:equivalentClass>\n"
                   + out.collection("unionOf", ["Hot", "Medium", "Mild"], 1)
                   + "\n</owl:equivalentClass>"])
    for level in ("Hot", "Medium", "Mild"):
        klass(level, [sub("Heat")])
    out.add('<rdf:Description>\n    <rdf:type rdf:resource="http://www.w3.org/2002/07/owl#AllDisjointClasses"/>\n'
            '    <owl:members rdf:parseType="Collection">\n'
            + "".join(f'        <rdf:Description rdf:about="{base}#{n}"/>\n'
                      for n in ("Hot", "Medium", "Mild"))
            + "    </owl:members>\n</rdf:Description>\n")
    out.add('<rdf:Description>\n    <rdf:type rdf:resource="http://www.w3.org/2002/07/owl#AllDisjointClasses"/>\n'
            '    <owl:members rdf:parseType="Collection">\n'
            + "".join(f'        <rdf:Description rdf:about="{base}#{n}"/>\n' for n in BASES)
            + "    </owl:members>\n</rdf:Description>\n")
    klass("NamedPizza", [sub("Pizza")])
    for pizza, toppings in PIZZAS.items():
        body = [sub("NamedPizza")]
        body += [sub_expression(out.restriction("hasTopping", "someValuesFrom", t + "Topping", 1))
                 for t in toppings]
        closure = out.collection("unionOf", [t + "Topping" for t in toppings], 2)
        body.append(sub_expression(out.restriction("hasTopping", "allValuesFrom", closure, 1)))
        crust = "DeepPanBase" if pizza in DEEP_PAN else "ThinBase"
        body.append(sub_expression(out.restriction("hasBase", "someValuesFrom", crust, 1)))
        if pizza in ITALIAN:
            body.append(sub_expression(
                "    <owl:Restriction>\n"
                f'        <owl:onProperty rdf:resource="{base}#hasCountryOfOrigin"/>\n'
                f'        <owl:hasValue rdf:resource="{base}#Italy"/>\n'
                "    </owl:Restriction>"))
        body += disjoint(list(PIZZAS), pizza)
        body.append(f'<skos:prefLabel xml:lang="it">{pizza}</skos:prefLabel>')
        klass(pizza, body)

    def defined(name: str, parts: str, label: str) -> None:
        klass(name, ["<owl:equivalentClass>\n    <owl:Class>\n"
                     '        <owl:intersectionOf rdf:parseType="Collection">\n'
                     f'            <rdf:Description rdf:about="{base}#Pizza"/>\n'
                     f"{parts}\n        </owl:intersectionOf>\n    </owl:Class>\n"
                     "</owl:equivalentClass>"], label)

    defined("CheesyPizza", out.restriction("hasTopping", "someValuesFrom", "CheeseTopping", 3),
            "pizza with cheese")
    defined("MeatyPizza", out.restriction("hasTopping", "someValuesFrom", "MeatTopping", 3),
            "pizza with meat")
    defined("ThinCrustPizza", out.restriction("hasBase", "someValuesFrom", "ThinBase", 3),
            "thin crust pizza")
    meat_or_fish = out.collection("unionOf", ["MeatTopping", "FishTopping"], 5)
    not_meat = ("            <owl:Class>\n                <owl:complementOf>\n"
                + out.restriction("hasTopping", "someValuesFrom", meat_or_fish, 5)
                + "\n                </owl:complementOf>\n            </owl:Class>")
    defined("VegetarianPizza", not_meat, "vegetarian pizza")
    hot = ("                <owl:Class>\n"
           '                    <owl:intersectionOf rdf:parseType="Collection">\n'
           f'                        <rdf:Description rdf:about="{base}#Topping"/>\n'
           + out.restriction("hasHeat", "someValuesFrom", "Hot", 6)
           + "\n                    </owl:intersectionOf>\n                </owl:Class>")
    defined("SpicyPizza", out.restriction("hasTopping", "someValuesFrom", hot, 3), "spicy pizza")
    defined("GenerousPizza",
            "            <owl:Restriction>\n"
            f'                <owl:onProperty rdf:resource="{base}#hasTopping"/>\n'
            '                <owl:minCardinality rdf:datatype="http://www.w3.org/2001/XMLSchema#nonNegativeInteger">5</owl:minCardinality>\n'
            "            </owl:Restriction>", "pizza with five toppings or more")
    defined("LightPizza",
            "            <owl:Restriction>\n"
            f'                <owl:onProperty rdf:resource="{base}#hasCalories"/>\n'
            "                <owl:someValuesFrom>\n                    <rdfs:Datatype>\n"
            '                        <owl:onDatatype rdf:resource="http://www.w3.org/2001/XMLSchema#integer"/>\n'
            '                        <owl:withRestrictions rdf:parseType="Collection">\n'
            '                            <rdf:Description>\n'
            '                                <xsd:maxExclusive rdf:datatype="http://www.w3.org/2001/XMLSchema#integer">400</xsd:maxExclusive>\n'
            "                            </rdf:Description>\n"
            "                        </owl:withRestrictions>\n"
            "                    </rdfs:Datatype>\n                </owl:someValuesFrom>\n"
            "            </owl:Restriction>", "pizza under 400 calories")
    klass("ClassicMargherita", [f'<owl:equivalentClass rdf:resource="{base}#Margherita"/>'])
    klass("Country", ["<owl:equivalentClass>\n    <owl:Class>\n"
                      '        <owl:oneOf rdf:parseType="Collection">\n'
                      + "".join(f'            <rdf:Description rdf:about="{base}#{c}"/>\n'
                                for c in COUNTRIES)
                      + "        </owl:oneOf>\n    </owl:Class>\n</owl:equivalentClass>"])
    out.add("<!-- General class axioms -->")
    out.add("<owl:Class>\n"
            '    <owl:intersectionOf rdf:parseType="Collection">\n'
            f'        <rdf:Description rdf:about="{base}#Pizza"/>\n'
            + out.restriction("hasTopping", "someValuesFrom", "FishTopping", 2)
            + f'\n    </owl:intersectionOf>\n    <rdfs:subClassOf rdf:resource="{base}#MeatyPizza"/>\n'
            "</owl:Class>\n")
    out.add("<!-- Individuals -->")
    for country in COUNTRIES:
        out.add(f'<owl:NamedIndividual rdf:about="{base}#{country}">\n'
                f'    <rdf:type rdf:resource="{base}#Country"/>\n</owl:NamedIndividual>\n')
    out.add(f'<owl:NamedIndividual rdf:about="{base}#TonightsMargherita">\n'
            f'    <rdf:type rdf:resource="{base}#Margherita"/>\n'
            '    <hasCalories rdf:datatype="http://www.w3.org/2001/XMLSchema#integer">263</hasCalories>\n'
            f'    <hasCountryOfOrigin rdf:resource="{base}#Italy"/>\n</owl:NamedIndividual>\n')
    out.add('<rdf:Description>\n    <rdf:type rdf:resource="http://www.w3.org/2002/07/owl#AllDifferent"/>\n'
            '    <owl:distinctMembers rdf:parseType="Collection">\n'
            + "".join(f'        <rdf:Description rdf:about="{base}#{c}"/>\n' for c in COUNTRIES)
            + "    </owl:distinctMembers>\n</rdf:Description>")
    return out.text(header)


# ---------------------------------------------------------------------------
# robots/: a robotics ontology with imports and foreign namespaces
# ---------------------------------------------------------------------------

ROBOT_CORE = """\
@prefix :      <http://example.org/robots/core#> .
@prefix parts: <http://example.org/robots/parts#> .
@prefix pos:   <http://example.org/robots/positions#> .
@prefix task:  <http://example.org/robots/tasks#> .
@prefix upper: <http://example.org/upper/essentials#> .
@prefix owl:   <http://www.w3.org/2002/07/owl#> .
@prefix rdf:   <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .
@prefix rdfs:  <http://www.w3.org/2000/01/rdf-schema#> .
@prefix xsd:   <http://www.w3.org/2001/XMLSchema#> .
@prefix dcterms: <http://purl.org/dc/terms/> .

<http://example.org/robots/core> a owl:Ontology ;
    owl:versionIRI <http://example.org/robots/core/2.0> ;
    owl:imports <http://example.org/robots/robot-parts> ,
                <http://example.org/robots/positions/1.0> ,
                <http://example.org/robots/tasks> ,
                <http://example.org/upper/essentials> ;
    dcterms:title "Robots: core"@en ;
    rdfs:comment "Robots, their parts, the places they work in, what they do." .

# -- properties ----------------------------------------------------------------------
:hasPart a owl:ObjectProperty , owl:TransitiveProperty ;
    owl:inverseOf :partOf ; rdfs:subPropertyOf upper:relatedTo .
:partOf a owl:ObjectProperty .
:locatedIn a owl:ObjectProperty ; rdfs:range :Environment .
:contains a owl:ObjectProperty ; owl:inverseOf :locatedIn .
:performs a owl:ObjectProperty ; rdfs:domain :Robot ; rdfs:range task:Task .
:hasPose a owl:ObjectProperty , owl:FunctionalProperty ; rdfs:range pos:Pose .
:serialNumber a owl:DatatypeProperty , owl:FunctionalProperty ; rdfs:range xsd:string .

# -- classes -------------------------------------------------------------------------
:Device a owl:Class ; rdfs:subClassOf upper:Artifact ;
    rdfs:comment "Something built to do a job." .
:Robot a owl:Class ;
    rdfs:subClassOf :Device , upper:Agent ,
        [ a owl:Restriction ; owl:onProperty :hasPart ; owl:someValuesFrom parts:Processor ] ,
        [ a owl:Restriction ; owl:onProperty :hasPart ;
          owl:minQualifiedCardinality "1"^^xsd:nonNegativeInteger ; owl:onClass parts:Actuator ] ,
        [ a owl:Restriction ; owl:onProperty :hasPose ; owl:someValuesFrom pos:Pose ] ,
        [ a owl:Restriction ; owl:onProperty :serialNumber ; owl:cardinality 1 ] .
:MobileRobot a owl:Class ;
    owl:equivalentClass [ owl:intersectionOf ( :Robot
        [ a owl:Restriction ; owl:onProperty :hasPart ; owl:someValuesFrom parts:Wheel ] ) ] .
:LeggedRobot a owl:Class ;
    rdfs:subClassOf :Robot ,
        [ a owl:Restriction ; owl:onProperty :hasPart ;
          owl:minQualifiedCardinality "2"^^xsd:nonNegativeInteger ; owl:onClass parts:Leg ] .
:Manipulator a owl:Class ;
    owl:equivalentClass [ owl:intersectionOf ( :Robot
        [ a owl:Restriction ; owl:onProperty :hasPart ; owl:someValuesFrom parts:Gripper ] ) ] .
:MobileManipulator a owl:Class ;
    owl:equivalentClass [ owl:intersectionOf ( :MobileRobot :Manipulator ) ] .
:RobotGroup a owl:Class ;
    rdfs:subClassOf [ a owl:Restriction ; owl:onProperty :hasMember ;
                      owl:minQualifiedCardinality 2 ; owl:onClass :Robot ] .
:hasMember a owl:ObjectProperty .

:Environment a owl:Class ; rdfs:subClassOf upper:Region .
:Room a owl:Class ; rdfs:subClassOf :Environment .
:Corridor a owl:Class ; rdfs:subClassOf :Environment ; owl:disjointWith :Room .
:Workshop a owl:Class ;
    owl:equivalentClass [ owl:intersectionOf ( :Room
        [ a owl:Restriction ; owl:onProperty :contains ; owl:someValuesFrom :Robot ] ) ] .
:Warehouse a owl:Class ;
    owl:equivalentClass [ owl:intersectionOf ( :Room
        [ a owl:Restriction ; owl:onProperty :contains ; owl:someValuesFrom :MobileRobot ]
        [ a owl:Restriction ; owl:onProperty :contains ;
          owl:allValuesFrom [ owl:complementOf :LeggedRobot ] ] ) ] .

# the Device of the parts ontology is another class with the same local name
:Robot rdfs:seeAlso parts:Device .

# -- individuals ---------------------------------------------------------------------
:r2 a owl:NamedIndividual , :MobileRobot ; :serialNumber "R2-0042" ; :locatedIn :lab1 .
:lab1 a owl:NamedIndividual , :Workshop .
"""

ROBOT_PARTS = """<?xml version="1.0"?>
<rdf:RDF xmlns="http://example.org/robots/parts#"
     xml:base="http://example.org/robots/parts"
     xmlns:owl="http://www.w3.org/2002/07/owl#"
     xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#"
     xmlns:xsd="http://www.w3.org/2001/XMLSchema#"
     xmlns:rdfs="http://www.w3.org/2000/01/rdf-schema#">
    <owl:Ontology rdf:about="http://example.org/robots/robot-parts">
        <rdfs:label xml:lang="en">Robot parts</rdfs:label>
    </owl:Ontology>

    <owl:DatatypeProperty rdf:about="http://example.org/robots/parts#massKg">
        <rdfs:range rdf:resource="http://www.w3.org/2001/XMLSchema#decimal"/>
    </owl:DatatypeProperty>

    <owl:Class rdf:about="http://example.org/robots/parts#Device">
        <rdfs:comment>A part that is a device of its own.</rdfs:comment>
    </owl:Class>
    <owl:Class rdf:about="http://example.org/robots/parts#Part"/>
    <owl:Class rdf:about="http://example.org/robots/parts#Processor">
        <rdfs:subClassOf rdf:resource="http://example.org/robots/parts#Part"/>
        <rdfs:subClassOf rdf:resource="http://example.org/robots/parts#Device"/>
    </owl:Class>
    <owl:Class rdf:about="http://example.org/robots/parts#Actuator">
        <rdfs:subClassOf rdf:resource="http://example.org/robots/parts#Part"/>
    </owl:Class>
    <owl:Class rdf:about="http://example.org/robots/parts#Sensor">
        <rdfs:subClassOf rdf:resource="http://example.org/robots/parts#Part"/>
        <owl:disjointWith rdf:resource="http://example.org/robots/parts#Actuator"/>
    </owl:Class>
    <owl:Class rdf:about="http://example.org/robots/parts#Camera">
        <rdfs:subClassOf rdf:resource="http://example.org/robots/parts#Sensor"/>
    </owl:Class>
    <owl:Class rdf:about="http://example.org/robots/parts#Lidar">
        <rdfs:subClassOf rdf:resource="http://example.org/robots/parts#Sensor"/>
        <owl:disjointWith rdf:resource="http://example.org/robots/parts#Camera"/>
    </owl:Class>
    <owl:Class rdf:about="http://example.org/robots/parts#Wheel">
        <rdfs:subClassOf rdf:resource="http://example.org/robots/parts#Actuator"/>
    </owl:Class>
    <owl:Class rdf:about="http://example.org/robots/parts#Leg">
        <rdfs:subClassOf rdf:resource="http://example.org/robots/parts#Actuator"/>
        <owl:disjointWith rdf:resource="http://example.org/robots/parts#Wheel"/>
    </owl:Class>
    <owl:Class rdf:about="http://example.org/robots/parts#Gripper">
        <rdfs:subClassOf rdf:resource="http://example.org/robots/parts#Actuator"/>
        <rdfs:subClassOf>
            <owl:Restriction>
                <owl:onProperty rdf:resource="http://example.org/robots/parts#massKg"/>
                <owl:someValuesFrom rdf:resource="http://www.w3.org/2001/XMLSchema#decimal"/>
            </owl:Restriction>
        </rdfs:subClassOf>
    </owl:Class>
    <rdf:Description>
        <rdf:type rdf:resource="http://www.w3.org/2002/07/owl#AllDisjointClasses"/>
        <owl:members rdf:parseType="Collection">
            <rdf:Description rdf:about="http://example.org/robots/parts#Wheel"/>
            <rdf:Description rdf:about="http://example.org/robots/parts#Gripper"/>
            <rdf:Description rdf:about="http://example.org/robots/parts#Leg"/>
        </owl:members>
    </rdf:Description>
</rdf:RDF>
"""

ROBOT_POSITIONS = """\
@prefix :     <http://example.org/robots/positions#> .
@prefix owl:  <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix xsd:  <http://www.w3.org/2001/XMLSchema#> .

<http://example.org/robots/positions> a owl:Ontology ;
    owl:versionIRI <http://example.org/robots/positions/1.0> .

:relativeTo a owl:ObjectProperty .
:x a owl:DatatypeProperty ; rdfs:range xsd:double .
:y a owl:DatatypeProperty ; rdfs:range xsd:double .

:Pose a owl:Class ;
    rdfs:subClassOf [ a owl:Restriction ; owl:onProperty :relativeTo ;
                      owl:qualifiedCardinality "1"^^xsd:nonNegativeInteger ;
                      owl:onClass :CoordinateSystem ] ,
                    [ a owl:Restriction ; owl:onProperty :x ; owl:cardinality 1 ] .
:Position a owl:Class ; rdfs:subClassOf :Pose .
:Orientation a owl:Class ; rdfs:subClassOf :Pose ; owl:disjointWith :Position .
:CoordinateSystem a owl:Class .
:world a owl:NamedIndividual , :CoordinateSystem .
"""

ROBOT_TASKS = """\
@prefix :     <http://example.org/robots/tasks#> .
@prefix owl:  <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .

<http://example.org/robots/tasks> a owl:Ontology .
:Task a owl:Class .
:Navigation a owl:Class ; rdfs:subClassOf :Task .
:Grasping a owl:Class ; rdfs:subClassOf :Task .
:Inspection a owl:Class ; rdfs:subClassOf :Task ;
    rdfs:subClassOf [ a owl:Restriction ; owl:onProperty :needs ; owl:someValuesFrom :Navigation ] .
:needs a owl:ObjectProperty .
"""

CATALOG = """<?xml version="1.0" encoding="UTF-8" standalone="no"?>
<catalog prefer="public" xmlns="urn:oasis:names:tc:entity:xmlns:xml:catalog">
    <group id="Folder Repository, directory=, recursive=false, Auto-Update=false, version=2" prefer="public" xml:base="">
        <uri id="Automatically generated entry" name="http://example.org/robots/positions/1.0" uri="positions.ttl"/>
    </group>
</catalog>
"""

# ---------------------------------------------------------------------------
# constructs.ttl: one of each rarer construct
# ---------------------------------------------------------------------------

CONSTRUCTS = """\
@prefix :     <http://example.org/constructs#> .
@prefix owl:  <http://www.w3.org/2002/07/owl#> .
@prefix rdf:  <http://www.w3.org/1999/02/22-rdf-syntax-ns#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix xsd:  <http://www.w3.org/2001/XMLSchema#> .

<http://example.org/constructs> a owl:Ontology .

:knows a owl:ObjectProperty , owl:SymmetricProperty , owl:IrreflexiveProperty .
:parentOf a owl:ObjectProperty ; owl:propertyDisjointWith :knows .
:grandparentOf a owl:ObjectProperty ; owl:propertyChainAxiom ( :parentOf :parentOf ) .
:likes a owl:ObjectProperty .
:age a owl:DatatypeProperty .
:name a owl:DatatypeProperty .

:Person a owl:Class ; owl:hasKey ( :name ) .
:Narcissist a owl:Class ;
    owl:equivalentClass [ owl:intersectionOf ( :Person
        [ a owl:Restriction ; owl:onProperty :likes ; owl:hasSelf true ] ) ] .
:Child a owl:Class ;
    owl:equivalentClass [ owl:intersectionOf ( :Person
        [ a owl:Restriction ; owl:onProperty [ owl:inverseOf :parentOf ] ;
          owl:someValuesFrom :Person ] ) ] .
:Parent a owl:Class ;
    owl:equivalentClass [ owl:intersectionOf ( :Person
        [ a owl:Restriction ; owl:onProperty :parentOf ;
          owl:minQualifiedCardinality "1"^^xsd:nonNegativeInteger ; owl:onClass :Person ] ) ] .
:Childless a owl:Class ;
    owl:equivalentClass [ owl:intersectionOf ( :Person
        [ a owl:Restriction ; owl:onProperty :parentOf ; owl:maxCardinality 0 ] ) ] .
:OnlyChild a owl:Class ;
    rdfs:subClassOf :Child ,
        [ a owl:Restriction ; owl:onProperty [ owl:inverseOf :parentOf ] ;
          owl:allValuesFrom [ a owl:Restriction ; owl:onProperty :parentOf ;
                              owl:qualifiedCardinality 1 ; owl:onClass :Person ] ] .
:Adult a owl:Class ; rdfs:subClassOf :Person ,
    [ a owl:Restriction ; owl:onProperty :age ;
      owl:someValuesFrom [ a rdfs:Datatype ; owl:onDatatype xsd:integer ;
                           owl:withRestrictions ( [ xsd:minInclusive 18 ] ) ] ] .
:Teen a owl:Class ; rdfs:subClassOf :Person ; owl:disjointWith :Adult .
:Royal a owl:Class ;
    owl:equivalentClass [ owl:oneOf ( :ada :bob ) ] .
:Animal a owl:Class ; owl:disjointUnionOf ( :Cat :Dog ) .
:Cat a owl:Class ; rdfs:subClassOf :Animal .
:Dog a owl:Class ; rdfs:subClassOf :Animal .
:Pet a owl:Class ; rdfs:subClassOf :Animal ; owl:equivalentClass :Companion .
:Companion a owl:Class ; owl:equivalentClass :Pet .
:Loop a owl:Class ; rdfs:subClassOf :Cycle .
:Cycle a owl:Class ; rdfs:subClassOf :Loop .
:Adult owl:disjointWith :Adult .
[ owl:unionOf ( :Cat :Dog ) ] rdfs:subClassOf :Pet .
:Adult2 a rdfs:Class ; rdfs:subClassOf :Adult .
:Weekday a rdfs:Datatype ;
    owl:equivalentClass [ a rdfs:Datatype ; owl:oneOf ( "Mon" "Tue" ) ] .

:ada a owl:NamedIndividual , :Person ; :knows :bob ; :age 36 .
:bob a :Person ; owl:sameAs :robert .
[] a owl:NegativePropertyAssertion ; owl:sourceIndividual :ada ;
   owl:assertionProperty :parentOf ; owl:targetIndividual :bob .
[] a owl:AllDifferent ; owl:distinctMembers ( :ada :bob ) .
"""


def files() -> dict[Path, str]:
    robots = HERE / "robots"
    return {
        HERE / "pizzeria.owl": pizzeria(),
        robots / "robot-core.ttl": ROBOT_CORE,
        robots / "robot-parts.owl": ROBOT_PARTS,
        robots / "positions.ttl": ROBOT_POSITIONS,
        robots / "task-vocabulary.ttl": ROBOT_TASKS,
        robots / "catalog-v001.xml": CATALOG,
        HERE / "constructs.ttl": CONSTRUCTS,
    }


def main() -> None:
    for path, text in files().items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()

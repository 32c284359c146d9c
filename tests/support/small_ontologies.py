"""Small hand-written ontologies shared by the grounding and classification tests.

LAMP is small enough for the exact engine: one place concept ``Bright`` (a place that
contains a lamp) over one object concept, with every interval non-degenerate.
"""

LAMP = """
concept Environment, Object, Lamp, Bright
role contains
P(Environment) in [0.3, 0.6]
P(Object) in [0.4, 0.7]
P(contains) in [0.1, 0.5]
Lamp sub Object
P(Lamp | Object) in [0.2, 0.9]
Bright equiv Environment and some contains.Lamp
"""

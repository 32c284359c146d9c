"""Small hand-written ontologies shared by the grounding, classification and label tests.

LAMP is small enough for the exact engine: one place concept ``Bright`` (a place that
contains a lamp) over one object concept, with every interval non-degenerate. NESTED
stacks place concepts three deep over LAMP's priors. GATES has point probabilities, one
role used between every pair and every constructor of ALC.
"""

#: The role and object priors LAMP and NESTED share (after their concept declarations).
_LAMP_PRIORS = """role contains
P(Environment) in [0.3, 0.6]
P(Object) in [0.4, 0.7]
P(contains) in [0.1, 0.5]
Lamp sub Object
P(Lamp | Object) in [0.2, 0.9]
"""

LAMP = ("\nconcept Environment, Object, Lamp, Bright\n" + _LAMP_PRIORS
        + "Bright equiv Environment and some contains.Lamp\n")

NESTED = ("\nconcept Environment, Object, Lamp, Desk, Board, Room, Office, CornerOffice, Hall\n"
          + _LAMP_PRIORS + """Desk sub Object
P(Desk | Object) in [0.2, 0.9]
Board sub Object
P(Board | Object) in [0.2, 0.9]
Room equiv Environment and some contains.Desk
Office equiv Room and some contains.Lamp
CornerOffice equiv Office and some contains.Board
Hall equiv Environment and not some contains.Desk
""")

GATES = """
concept Environment, Object, Lamp, Bulb, Lit, Cosy, Bare, Odd
role r
P(Environment) in [0.6, 0.6]
P(Object) in [0.7, 0.7]
P(r) in [0.35, 0.35]
Lamp sub Object
P(Lamp | Object) in [0.4, 0.4]
Bulb sub Object and not Lamp
P(Bulb | Object and not Lamp) in [0.5, 0.5]
Lit equiv Lamp or (Bulb and some r.Lamp)
Cosy equiv Environment and some r.Lit
Bare equiv Environment and only r.(not Object)
Odd equiv Environment and ((Cosy and not Bare) or (Lit and top) or bottom)
"""

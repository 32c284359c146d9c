"""Exact credal inference at the scale of groundings: see ``engine``."""

from credal.inference.elimination.engine import Bracket, Elimination

__all__ = ["Bracket", "Elimination"]

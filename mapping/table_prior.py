"""A hand-written interval table: a small stand-in for the credal classifier.

It encodes the default ontology's definitions coarsely (exterior objects argue against
rooms, interior objects against hallways, monitors and cabinets against classrooms,
boards for them), so tests and benchmarks of the map can run with a known, cheap prior
source. The service uses the real classifier (``credal.classify``).
"""

from __future__ import annotations

from collections.abc import Mapping

from mapping.dirichlet import Interval
from mapping.sighting import Objects

EXTERIOR = frozenset({"Sign", "Extinguisher", "Switchbox"})
INTERIOR = frozenset({"Chair", "Table", "Monitor", "Cabinet", "Printer"})
OFFICE = frozenset({"Monitor", "Cabinet", "Printer"})


def table_prior(objects: Objects) -> dict[str, Interval]:
    """Intervals for Office, Classroom, Hallway and Room (a room of no other kind); a
    detection counts as seen however doubtful."""
    if isinstance(objects, Mapping):
        seen = {name for name, count in objects.items() if count > 0}
    else:
        seen = {detection.label for detection in objects}
    exterior, interior = bool(seen & EXTERIOR), bool(seen & INTERIOR)
    office, board = bool(seen & OFFICE), "Board" in seen
    if not seen:
        return {"Office": (0.1, 0.6), "Classroom": (0.1, 0.6), "Hallway": (0.1, 0.7),
                "Room": (0.1, 0.6)}
    rooms_excluded = exterior and not interior
    return {
        "Hallway": (0.0, 0.1) if interior else (0.5, 0.9) if exterior else (0.1, 0.7),
        "Office": (0.0, 0.1) if rooms_excluded else
                  (0.5, 0.9) if office else (0.05, 0.4) if board else (0.2, 0.6),
        "Classroom": (0.0, 0.1) if rooms_excluded or office else
                     (0.5, 0.9) if board else (0.2, 0.6),
        "Room": (0.0, 0.1) if rooms_excluded else
                (0.0, 0.3) if office or board else (0.3, 0.8) if interior else (0.1, 0.6),
    }

"""Whether an ontology fits the stored maps: what each map uses that an ontology lacks.

A map uses its region labels (fixed when it was created) and the object labels its
observations name. Under an ontology whose region labels miss one of the first, or
whose detector labels miss one of the second, the map's regions and queries cannot be
classified, so a new ontology is checked against every map before it is put in force
(``KnowledgeBase.replace``), and a map it does not fit is refused while it is in force
(docs/service.md, "Replacing the ontology").
"""

from __future__ import annotations

from dataclasses import dataclass

from api.service.errors import Conflict
from api.service.store import MapRecord, Store
from ontology.model import Ontology


@dataclass(frozen=True)
class Misfit:
    """A map an ontology does not fit, and what it uses that the ontology lacks."""

    map_id: str
    private: bool
    labels: tuple[str, ...]
    objects: tuple[str, ...]

    @property
    def missing(self) -> tuple[str, ...]:
        return (*self.labels, *self.objects)

    def describe(self) -> str:
        parts = []
        if self.labels:
            parts.append(f"region labels {', '.join(self.labels)}")
        if self.objects:
            parts.append(f"objects {', '.join(self.objects)}")
        return f"map {self.map_id!r} uses {' and '.join(parts)}"


def misfit_of(ontology: Ontology, record: MapRecord, objects: set[str]) -> Misfit | None:
    """What the map of ``record``, whose observations name ``objects``, uses that
    ``ontology`` lacks as region and detector labels; None when it fits."""
    roles = ontology.grounding
    region, detector = set(roles.region_labels), set(roles.detector_labels)
    labels = tuple(label for label in record.labels if label not in region)
    unknown = tuple(sorted(objects - detector))
    if not labels and not unknown:
        return None
    return Misfit(record.id, record.private, labels, unknown)


def objects_of(store: Store, map_id: str) -> set[str]:
    """Every object label the map's observations name."""
    return {label for entry in store.observations(map_id) for label in entry.payload["objects"]}


def misfits(ontology: Ontology, store: Store) -> tuple[Misfit, ...]:
    """Every stored map ``ontology`` does not fit, in the store's order."""
    found = (misfit_of(ontology, record, objects_of(store, record.id))
             for record in store.list_maps())
    return tuple(m for m in found if m is not None)


class MapsMisfitError(Conflict):
    """A new ontology that lacks concepts stored maps use: refused, nothing stored."""

    def __init__(self, found: tuple[Misfit, ...]) -> None:
        concepts = sorted({c for m in found for c in m.missing})
        super().__init__(
            f"the ontology was refused: {len(found)} stored map(s) use concepts it lacks "
            f"({', '.join(concepts)}); the previous version stays in force (add "
            "?force=true to put it in force anyway: those maps then answer 409 until an "
            "ontology fits them again)",
            details=[m.describe() for m in found])
        self.misfits = found


def map_misfit_error(misfit: Misfit, version: int) -> Conflict:
    """The answer of a map the ontology in force does not fit."""
    return Conflict(
        f"map {misfit.map_id!r} does not fit the ontology in force (version {version}): it "
        f"uses {', '.join(misfit.missing)}, which the ontology lacks; put in force an "
        "ontology that has them (PUT /ontology, or POST /ontology/versions/{n}/restore)",
        details=[misfit.describe()])

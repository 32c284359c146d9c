"""Table 1 of the CRALC semantic-mapping paper next to ours, with exact bounds beside L2U's.

The paper classifies six places (datapoints 1, 5, 7, 10, 13, 17) from the objects seen in
them and prints [lower, upper] of P(Office), P(Classroom), P(Hallway); every lower bound
is 0 at its three decimals, so the upper bounds are compared. Ours are computed twice:
under the default convention (a detection sets every other label false) and under the
paper's (every label but Board: the paper never sets Board false for a detected
object), each with L2U (the paper's engine) and with the exact engine, whose bounds are
over the whole credal set. A mark shows an L2U figure more than ``FITS`` from the
paper's; then the notes list what does not fit.

Monitor and Cabinet have identical axioms, so datapoint 5 (two monitors) must classify
exactly like 17 (two cabinets); the printed table's 13 equals its 17 instead, so its 5
and 13 look swapped, and each is also compared with the other's figures.
Times: CPU seconds of one exact classification (all four place concepts) with nothing
solved before (a fresh classifier), and the nodes of the plain grounding.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from credal.classify import Classifier
from credal.grounding import ground
from ontology import Ontology, default_ontology
from ontology.syntax import DetectionRule

FITS = 0.03
"""An L2U upper bound within this of the published one reproduces it."""

CONCEPTS = ("Office", "Classroom", "Hallway")
DATAPOINTS = {
    1: {"Chair": 3, "Table": 1, "Monitor": 1, "Cabinet": 1, "Door": 1},
    5: {"Chair": 2, "Table": 1, "Monitor": 2, "Cabinet": 1, "Door": 1},
    7: {"Door": 3, "Sign": 2, "Extinguisher": 1, "Switchbox": 1},
    10: {"Door": 2, "Sign": 2, "Extinguisher": 1, "Switchbox": 1, "Board": 1},
    13: {"Chair": 2, "Table": 2, "Monitor": 1, "Cabinet": 1, "Door": 1},
    17: {"Chair": 2, "Table": 1, "Monitor": 1, "Cabinet": 2, "Door": 1},
}
PUBLISHED = {  # upper bounds; every published lower bound is 0
    "Office": (0.502, 0.602, 0.001, 0.001, 0.554, 0.554),
    "Classroom": (0.450, 0.532, 0.060, 0.060, 0.385, 0.385),
    "Hallway": (0.020, 0.020, 0.767, 0.767, 0.020, 0.020),
}
SWAPPED = {5: 13, 13: 5}


def paper_convention(ontology: Ontology) -> Ontology:
    """The ontology with the paper's rule in place of its own default detection rule:
    ``detection sets false other labels except Board``."""
    axioms = [a for a in ontology.axioms if not (isinstance(a, DetectionRule) and a.label is None)]
    return Ontology.of((*axioms, DetectionRule(None, None, ("Board",))), ontology.iri)


CONVENTIONS: dict[str, Callable[[], Ontology]] = {
    "default: a detection sets every other label false": default_ontology,
    "paper: every label but Board": lambda: paper_convention(default_ontology()),
}


def published(datapoint: int, concept: str) -> float:
    return PUBLISHED[concept][list(DATAPOINTS).index(datapoint)]


def described(objects: dict[str, int]) -> str:
    """``3 chairs, table, ...``"""
    def plural(label: str) -> str:
        return label + ("es" if label.endswith("x") else "s")

    return ", ".join(f"{n} {plural(label.lower())}" if n > 1 else label.lower()
                     for label, n in objects.items())


@dataclass(frozen=True)
class Row:
    """One concept of one datapoint under one convention."""

    datapoint: int
    objects: str
    concept: str
    paper: float
    swapped: float  # the published figure of the other datapoint of 5 and 13
    l2u: tuple[float, float]
    exact: tuple[float, float]
    source: str
    nodes: int
    cpu: float

    def published(self, key: str) -> float:
        return self.paper if key == "paper" else self.swapped


def convention_rows(ontology: Ontology) -> list[Row]:
    rows = []
    for datapoint, objects in DATAPOINTS.items():
        start = time.process_time()
        exact = Classifier(ontology).classify(objects, engine="exact")
        seconds = time.process_time() - start
        loopy = Classifier(ontology).classify(objects)
        nodes = len(ground(ontology, objects, lift=False).network)
        for concept in CONCEPTS:
            rows.append(Row(
                datapoint=datapoint,
                objects=described(objects),
                concept=concept,
                paper=published(datapoint, concept),
                swapped=published(SWAPPED.get(datapoint, datapoint), concept),
                l2u=loopy.intervals[concept],
                exact=exact.intervals[concept],
                source=exact.sources[concept],
                nodes=nodes,
                cpu=seconds,
            ))
    return rows


def interval(bounds: tuple[float, float]) -> str:
    return f"[{bounds[0]:.3f}, {bounds[1]:.3f}]"


def print_rows(rows: list[Row]) -> None:
    width = max(len(row.objects) for row in rows)
    print(f"{'dp':>3}  {'objects':<{width}}  {'concept':<9} {'paper':>11}     {'l2u':>14}  "
          f"{'exact':>14}  {'exact-l2u':>9}  {'nodes':>5}  {'cpu s':>5}")
    for row in rows:
        l2u_high, exact_high = row.l2u[1], row.exact[1]
        mark = "".join("*" for key in ("paper", "swapped")
                       if abs(l2u_high - row.published(key)) > FITS)
        source = "" if row.source == "exact" else f" ({row.source})"
        print(f"{row.datapoint:>3}  {row.objects:<{width}}  {row.concept:<9} "
              f"[0, {row.paper:.3f}]{mark:<3}  {interval(row.l2u):>14}  "
              f"{interval(row.exact):>14}{source}  {exact_high - l2u_high:>+9.3f}  "
              f"{row.nodes:>5}  {row.cpu:>5.2f}")


def misfits(rows: list[Row], key: str) -> list[str]:
    return [f"{row.datapoint} {row.concept} (l2u {row.l2u[1]:.3f}, paper "
            f"{row.published(key):.3f})" for row in rows
            if abs(row.l2u[1] - row.published(key)) > FITS]


def main() -> None:
    print((__doc__ or "").split("\n\n")[0])
    print(f"(*: the L2U upper bound is more than {FITS} from the paper's; **: also from the "
          "figure of the other datapoint of 5 and 13)")
    for name, ontology in CONVENTIONS.items():
        rows = convention_rows(ontology())
        print()
        print(f"convention {name}")
        print_rows(rows)
        as_printed, swapped = misfits(rows, "paper"), misfits(rows, "swapped")
        print(f"  L2U within {FITS} of the paper: {len(rows) - len(as_printed)} of "
              f"{len(rows)} as printed, {len(rows) - len(swapped)} of {len(rows)} with "
              "datapoints 5 and 13 swapped")
        print(f"  not fitting as printed: {', '.join(as_printed) or 'none'}")
        print(f"  not fitting with 5 and 13 swapped: {', '.join(swapped) or 'none'}")
        worst = max(rows, key=lambda r: abs(r.exact[1] - r.l2u[1]))
        cpu = [r.cpu for r in rows]
        print(f"  exact vs L2U upper bounds: largest gap {abs(worst.exact[1] - worst.l2u[1]):.3f} "
              f"({worst.datapoint} {worst.concept}: exact {worst.exact[1]:.3f}, "
              f"l2u {worst.l2u[1]:.3f}); exact classification "
              f"{min(cpu):.2f}-{max(cpu):.2f} s CPU per datapoint")
    print()
    print("notes: Monitor and Cabinet have identical axioms, so datapoints 5 and 17 must "
          "agree (ours do); the printed 13 agrees with 17 instead, so the printed 5 and 13 "
          "look swapped. Under the default convention Board is false for every detected "
          "object, which lowers Classroom; the paper's figures need Board left free.")


if __name__ == "__main__":
    main()

"""Labelling tours of buildings of other ontologies: ``credalmap label`` on the simulator's
ring furnished from each ontology's own definitions (``mapping.simulation.
ontology_furnishing``), with nothing but the ontology changed.

Per ontology and seed: frames, regions of the map, label accuracy (share of frames whose
region's most probable label is the true one; chance is one over the number of labels),
segmentation Jaccard, and CPU seconds of the run. ``indoor`` and ``home`` are bundled;
``hospital`` (benchmarks/data/hospital.cralc) was written for this benchmark and nothing
was tuned on it. Seeds 0 and 1 were looked at while the furnisher and home.cralc were
written; seeds 2 to 5 were not, and are reported apart (docs/benchmarks.md, "ontologies").
"""

from __future__ import annotations

import io
import json
import tempfile
import time
from pathlib import Path

import numpy as np

import ontology
from api.labeling import LabelingOptions, label_dataset
from api.labeling.sample import write_sample_tour
from mapping.simulation.ontology_furnishing import settings_of
from ontology.formats import read_ontology

DATA = Path(__file__).parent / "data"
ONTOLOGIES = {
    "indoor": (ontology.DEFAULT_ONTOLOGY_PATH, "Hallway"),
    "home": (ontology.DEFAULT_ONTOLOGY_PATH.with_name("home.cralc"), "Hallway"),
    "hospital": (DATA / "hospital.cralc", "Corridor"),
}
SEEN_SEEDS = (0, 1)
HELD_OUT_SEEDS = (2, 3, 4, 5)
LAPS = 1


def run(name: str, seed: int, root: Path) -> dict[str, float]:
    path, corridor = ONTOLOGIES[name]
    settings = settings_of(read_ontology(path), corridor, laps=LAPS)
    start = time.process_time()
    sample = write_sample_tour(root / f"{name}-{seed}", seed, settings)
    out = root / f"{name}-{seed}-out"
    summary = label_dataset(LabelingOptions(sample.folder, out, ontology=path), io.StringIO())
    scores = json.loads((out / "accuracy.json").read_text())
    return {"frames": summary.frames, "regions": summary.regions,
            "labels": len(settings.labels), "accuracy": scores["label_accuracy"],
            "jaccard": scores["segmentation_jaccard"], "cpu": time.process_time() - start}


def main() -> None:
    print(f"{'ontology':<9} {'seeds':<9} {'labels':>6} {'frames':>7} {'regions':>8} "
          f"{'accuracy':>9} {'worst':>6} {'Jaccard':>8} {'CPU s':>6}")
    with tempfile.TemporaryDirectory(prefix="bench-ontologies-") as folder:
        for name in ONTOLOGIES:
            for kind, seeds in (("seen", SEEN_SEEDS), ("held out", HELD_OUT_SEEDS)):
                rows = [run(name, seed, Path(folder)) for seed in seeds]
                mean = {key: float(np.mean([r[key] for r in rows])) for key in rows[0]}
                worst = min(r["accuracy"] for r in rows)
                print(f"{name:<9} {kind:<9} {rows[0]['labels']:>6} {mean['frames']:>7.1f} "
                      f"{mean['regions']:>8.1f} {mean['accuracy']:>9.3f} {worst:>6.3f} "
                      f"{mean['jaccard']:>8.3f} {mean['cpu']:>6.1f}", flush=True)


if __name__ == "__main__":
    main()

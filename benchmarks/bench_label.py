"""``credalmap label`` throughput: frames per second end to end, in-process and on a Dask
LocalCluster of 1 and 2 worker processes, on the sample tour with rendered frames.

"end to end" is the wall time of the whole run over the frames, "frame stage" the
distributable part alone; the per-area and whole pose-graph optimisation times are
printed too. On fewer free cores than workers the 2-worker figure measures contention
(docs/benchmarks.md, "label").
"""

from __future__ import annotations

import io
import json
import os
import tempfile
import time
from pathlib import Path

from api.labeling import LabelingOptions, label_dataset
from api.labeling.sample import write_sample_tour
from mapping.simulator import SimulationSettings

SEED = 11
SETTINGS = SimulationSettings(laps=1)
CONFIGURATIONS = (("in-process", None), ("dask, 1 worker", 1), ("dask, 2 workers", 2))


def main() -> None:
    with tempfile.TemporaryDirectory(prefix="bench-label-") as folder:
        root = Path(folder)
        sample = write_sample_tour(root, seed=SEED, settings=SETTINGS, rendered=True)
        frames = len(sample.tour.frames)
        print(f"sample tour: {frames} rendered frames, {len(os.sched_getaffinity(0))} "
              f"usable cores")
        print(f"{'run':<16} {'end to end':>12} {'frame stage':>12}")
        all_timings = []
        for name, workers in CONFIGURATIONS:
            out = root / f"out-{workers or 0}"
            start = time.perf_counter()
            label_dataset(LabelingOptions(sample.folder, out, templates=sample.templates,
                                          workers=workers), io.StringIO())
            seconds = time.perf_counter() - start
            timings = json.loads((out / "timings.json").read_text())
            all_timings.append(timings)
            print(f"{name:<16} {frames / seconds:>8.2f} f/s "
                  f"{timings['frames_per_second']:>8.2f} f/s", flush=True)
        first_timings = all_timings[0]
        print(f"pose graphs (in-process): {len(first_timings['areas'])} areas, sum "
              f"{first_timings['area_seconds_sum'] * 1e3:.2f} ms, largest "
              f"{first_timings['area_seconds_max'] * 1e3:.2f} ms; whole graph "
              f"{first_timings['whole']['seconds'] * 1e3:.2f} ms")


if __name__ == "__main__":
    main()

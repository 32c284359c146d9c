"""Regenerate ``tour.json`` from the simulator: ``python -m api.sample.generate``.

The bundled sample tour is the simulator's default tour (``mapping.simulator``, seed 0),
the same tour ``api.labeling.sample`` writes as a dataset, so the map the service
loads as ``sample`` can be scored against ground truth. Each observation is in exactly
the JSON that ``POST /maps/{id}/observations`` takes; the ground truth per observation
(``truth``: true region, label and place) sits beside the observations and is not sent.
The first stop in an office carries the description "this is the office".
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from mapping.frame import Frame, truths_of
from mapping.simulator import simulate_tour

TOUR_PATH = Path(__file__).parent / "tour.json"
SEED = 0
DESCRIPTION = "this is the office"


def sample_tour_json(seed: int = SEED) -> dict[str, Any]:
    """The sample tour document (module docstring)."""
    frames = simulate_tour(seed).frames
    truths = truths_of(frames)
    described = next(f.index for f, t in zip(frames, truths, strict=True) if t.label == "Office")
    observations = []
    for frame in frames:
        observation = _observation(frame)
        if frame.index == described:
            observation["label_text"] = DESCRIPTION
        observations.append(observation)
    return {
        "description": (f"The simulator's default tour (mapping.simulator, seed {seed}): "
                        "two laps of a hallway ring with offices and classrooms off it. "
                        "Odometry is the absolute reading at each stop; objects are what "
                        "the detector counted there; relative are measured poses to "
                        "earlier stops. Regenerate with python -m api.sample.generate."),
        "seed": seed,
        "observations": observations,
        "truth": [{"region": t.region, "label": t.label, "place": t.place} for t in truths],
    }


def _observation(frame: Frame) -> dict[str, Any]:
    return {
        "odometry": _pose(frame.odometry),
        "objects": dict(frame.objects),
        "relative": [{"target": m.target, "pose": _pose(m.pose),
                      "sigmas": _pose(m.sigmas)}
                     for m in frame.relative],
    }


def _pose(pose: tuple[float, float, float]) -> dict[str, float]:
    """x, y, theta as the API names them (poses and their sigmas alike)."""
    return {"x": pose[0], "y": pose[1], "theta": pose[2]}



def main() -> None:
    TOUR_PATH.write_text(json.dumps(sample_tour_json(), indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()

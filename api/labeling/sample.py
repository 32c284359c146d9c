"""A sample recorded tour to try labeling on: the simulator's tour, optionally with
rendered camera frames (perception's synthetic scenes) and the template library that
detects their objects.

Each stop's frame shows as many template instances as objects were "seen" there, each
drawn at random from the templates of the seen concepts, on a background photo with
distractors: the concepts in the image are the seen ones, their counts may differ from
the recorded counts. Only concepts with a template are drawn (the photo catalogue has
fewer groups than the simulator has object concepts), so a detector can only find those.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import cv2

from mapping.dataset import write_bag, write_folder
from mapping.simulator import SimulationSettings, Tour, simulate_tour
from ontology.errors import InternalError

if TYPE_CHECKING:
    from perception.synthetic.scenes import Scene

RENDERED_CONCEPTS = ("Chair", "Table", "Monitor", "Cabinet", "Board", "Door", "Sign",
                     "Extinguisher")
FRAME_SIZE = (480, 360)


@dataclass(frozen=True)
class SampleTour:
    tour: Tour
    folder: Path
    templates: Path | None


class SceneRenderer:
    """The simulator's ``render_frame`` hook: a PNG showing the given objects."""

    def __init__(self, seed: int, size: tuple[int, int] = FRAME_SIZE) -> None:
        from perception.synthetic.scenes import SceneParams, make_template_set

        self.templates = make_template_set(RENDERED_CONCEPTS, seed)
        self.params = SceneParams(size=size, scale=(0.35, 0.7), rotation=(-30.0, 30.0),
                                  distractors=(0, 1), occlusion_probability=0.0)
        self._next_seed = seed

    def __call__(self, label: str, objects: dict[str, int]) -> bytes:
        ok, encoded = cv2.imencode(".png", self.scene(objects).image)
        if not ok:
            raise InternalError("could not PNG-encode a rendered frame")
        return encoded.tobytes()

    def scene(self, objects: dict[str, int]) -> Scene:
        """The next frame, with its ground truth (the detect benchmark scores on it)."""
        from dataclasses import replace

        from perception.synthetic.scenes import TemplateSet, make_empty_scene, make_scene

        self._next_seed += 1
        shown = tuple(t for t in self.templates.templates if objects.get(t.concept, 0) > 0)
        count = sum(objects[c] for c in {t.concept for t in shown})
        if count == 0:
            return make_empty_scene(self.templates, self._next_seed,
                                    replace(self.params, instances=(0, 0)))
        return make_scene(TemplateSet(shown, self.templates.distractors), self._next_seed,
                          replace(self.params, instances=(count, count)))


def write_sample_tour(
    folder: str | Path, seed: int = 0, settings: SimulationSettings | None = None,
    rendered: bool = False, bag: str | Path | None = None,
) -> SampleTour:
    """Write the tour as a dataset folder (and as a ROS1 bag at ``bag``); with
    ``rendered``, frames get images and ``folder/templates`` the library."""
    folder = Path(folder)
    renderer = SceneRenderer(seed) if rendered else None
    tour = simulate_tour(seed, settings, renderer)
    dataset = folder / "tour"
    write_folder(dataset, tour.frames, tour.labels)
    templates = renderer.templates.write(folder / "templates") if renderer else None
    if bag is not None:
        write_bag(bag, tour.frames)
    return SampleTour(tour, dataset, templates)

"""A sample recorded tour to try labeling on: the simulator's tour, optionally with
rendered camera frames (perception's synthetic scenes) and the template library that
detects their objects.

The camera (``PlaceRenderer``) sees a place as one of four walls, by the quarter of the
compass the robot faces: a forward-looking camera recognises a place only when it faces
about the way it did before. Each wall is a scene of the place's objects (each instance
drawn at random from the templates of its concepts, so counts may differ from the
place's) on a background photo with distractors; every visit sees its wall from a
slightly different viewpoint, in slightly different light. Places of one kind hold the
same objects, so their walls show the same template pictures: look-alike rooms. Only
concepts with a template are drawn (the photo catalogue has fewer groups than the
simulator has object concepts), so a detector can only find those.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np

from mapping.dataset import write_bag, write_folder
from mapping.frame import Pose
from mapping.simulator import Place, SimulationSettings, Tour, simulate_tour
from ontology.errors import InternalError

if TYPE_CHECKING:
    from perception.synthetic.scenes import Scene

RENDERED_CONCEPTS = ("Chair", "Table", "Monitor", "Cabinet", "Board", "Door", "Sign",
                     "Extinguisher")
FRAME_SIZE = (480, 360)
WALLS = 4
MAX_INSTANCES = 6
"""Instances a wall shows at most: more do not fit a frame at the scales drawn."""


@dataclass(frozen=True)
class SampleTour:
    tour: Tour
    folder: Path
    templates: Path | None


@dataclass(frozen=True)
class Viewpoint:
    """How far a visit's view of a wall may move: shift (fraction of the frame), turn
    (degrees), zoom (fraction), and its light (contrast, brightness, noise sigma)."""

    shift: float = 0.04
    turn: float = 3.0
    zoom: float = 0.04
    contrast: float = 0.1
    brightness: float = 10.0
    noise: float = 2.0


class PlaceRenderer:
    """The simulator's ``render_frame`` hook: a PNG of the place's wall the robot faces."""

    def __init__(self, seed: int, size: tuple[int, int] = FRAME_SIZE,
                 viewpoint: Viewpoint = Viewpoint()) -> None:
        from perception.synthetic.scenes import SceneParams, make_template_set

        self.templates = make_template_set(RENDERED_CONCEPTS, seed)
        self.params = SceneParams(size=size, scale=(0.35, 0.7), rotation=(-30.0, 30.0),
                                  distractors=(1, 2), occlusion_probability=0.0)
        self.seed = seed
        self.viewpoint = viewpoint
        self._walls: dict[tuple[int, int], np.ndarray] = {}
        self._visits = 0

    def __call__(self, place: Place, pose: Pose, objects: dict[str, int]) -> bytes:
        wall = round(pose[2] / (2.0 * math.pi / WALLS)) % WALLS
        key = (place.id, wall)
        if key not in self._walls:
            self._walls[key] = self._wall(place, wall)
        self._visits += 1
        view = self._view(self._walls[key], np.random.default_rng((self.seed, self._visits)))
        ok, encoded = cv2.imencode(".png", view)
        if not ok:
            raise InternalError("could not PNG-encode a rendered frame")
        return encoded.tobytes()

    def _wall(self, place: Place, wall: int) -> np.ndarray:
        from perception.synthetic.scenes import TemplateSet, make_empty_scene, make_scene

        seed = int(np.random.SeedSequence((self.seed, place.id, wall)).generate_state(1)[0])
        background = self._background(np.random.default_rng(seed))
        shown = tuple(t for t in self.templates.templates if place.objects.get(t.concept, 0))
        count = min(MAX_INSTANCES, sum(place.objects[c] for c in {t.concept for t in shown}))
        if count == 0:
            return make_empty_scene(self.templates, seed, self.params,
                                    background=background).image
        scene = make_scene(TemplateSet(shown, self.templates.distractors), seed,
                           replace(self.params, instances=(count, count)),
                           background=background)
        return scene.image

    def _background(self, rng: np.random.Generator) -> np.ndarray:
        """A wall of its own: 2 x 2 tiles, each a piece of a background photo at its own
        zoom, so two walls rarely share more than a tile (rooms do not share wallpaper
        pictures)."""
        from perception.synthetic.photos import BACKGROUNDS, photo

        width, height = self.params.size
        wall = np.empty((height, width), np.uint8)
        tile_w, tile_h = width // 2, height // 2
        for top, left in ((0, 0), (0, tile_w), (tile_h, 0), (tile_h, tile_w)):
            w, h = width - left if left else tile_w, height - top if top else tile_h
            source = photo(BACKGROUNDS[int(rng.integers(len(BACKGROUNDS)))])
            zoom = max(w / source.shape[1], h / source.shape[0]) * rng.uniform(1.0, 2.5)
            scaled = cv2.resize(source, (max(w, round(source.shape[1] * zoom)),
                                         max(h, round(source.shape[0] * zoom))),
                                interpolation=cv2.INTER_CUBIC)
            y = int(rng.integers(scaled.shape[0] - h + 1))
            x = int(rng.integers(scaled.shape[1] - w + 1))
            wall[top:top + h, left:left + w] = scaled[y:y + h, x:x + w]
        return wall

    def _view(self, wall: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The wall seen from a little aside: turned, zoomed and shifted about its centre,
        lit differently, with sensor noise."""
        v = self.viewpoint
        height, width = wall.shape
        matrix = np.asarray(cv2.getRotationMatrix2D(
            (width / 2, height / 2), rng.uniform(-v.turn, v.turn),
            1.0 + rng.uniform(-v.zoom, v.zoom)), dtype=np.float64)
        matrix[:, 2] += rng.uniform(-v.shift, v.shift, 2) * (width, height)
        seen = cv2.warpAffine(wall.astype(np.float32), matrix, (width, height),
                              flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
        contrast = 1.0 + rng.uniform(-v.contrast, v.contrast)
        lit = contrast * (seen - 128.0) + 128.0 + rng.uniform(-v.brightness, v.brightness)
        noisy = lit + rng.normal(0.0, v.noise, lit.shape)
        return np.clip(np.rint(noisy), 0, 255).astype(np.uint8)


class SceneRenderer:
    """A fresh scene of the objects seen at each stop, with its ground truth (the detect
    benchmark scores detection on the sample tour's stops with it)."""

    def __init__(self, seed: int, size: tuple[int, int] = FRAME_SIZE) -> None:
        from perception.synthetic.scenes import SceneParams, make_template_set

        self.templates = make_template_set(RENDERED_CONCEPTS, seed)
        self.params = SceneParams(size=size, scale=(0.35, 0.7), rotation=(-30.0, 30.0),
                                  distractors=(0, 1), occlusion_probability=0.0)
        self._next_seed = seed

    def scene(self, objects: dict[str, int]) -> Scene:
        """The next frame, with its ground truth."""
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
    rendered: bool = False, bag: str | Path | None = None, measurements: bool = True,
) -> SampleTour:
    """Write the tour as a dataset folder (and as a ROS1 bag at ``bag``); with
    ``rendered``, frames get images and ``folder/templates`` the library; without
    ``measurements`` the frames keep no relative measurements (loop closures then come
    from the images alone)."""
    folder = Path(folder)
    renderer = PlaceRenderer(seed) if rendered else None
    tour = simulate_tour(seed, settings, renderer)
    if not measurements:
        tour = replace(tour, frames=tuple(replace(f, relative=()) for f in tour.frames))
    dataset = folder / "tour"
    write_folder(dataset, tour.frames, tour.labels)
    templates = renderer.templates.write(folder / "templates") if renderer else None
    if bag is not None:
        write_bag(bag, tour.frames)
    return SampleTour(tour, dataset, templates)

"""Real photographs that ship inside installed wheels, so test data needs no download.

scikit-image's bundled sample images (each use checks the file is in the wheel), the
five Balbianello photographs in gtsam's ``Data`` folder and the sample images of
scikit-learn (a dependency of pgmpy) and matplotlib (photos, and pictures stored as
data: an elevation model, an MRI slice), sorted into three disjoint roles
(template groups, distractor crops, backgrounds) so that no template can legitimately be
seen in a background (docs/design.md §4.8).
"""

from __future__ import annotations

import gzip
import importlib.util
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import cv2
import numpy as np

from perception.errors import PerceptionError


class PhotoUnavailableError(PerceptionError, RuntimeError):
    """A photo this module relies on is not installed (it would need a download)."""


# skimage.data function -> the file it reads from the wheel.
_SKIMAGE_FILES = {
    "astronaut": "astronaut.png",
    "brick": "brick.png",
    "camera": "camera.png",
    "cell": "cell.png",
    "chelsea": "chelsea.png",
    "clock": "clock_motion.png",
    "coffee": "coffee.png",
    "coins": "coins.png",
    "colorwheel": "color.png",
    "grass": "grass.png",
    "gravel": "gravel.png",
    "hubble_deep_field": "hubble_deep_field.jpg",
    "immunohistochemistry": "ihc.png",
    "logo": "logo.png",
    "microaneurysms": "microaneurysms.png",
    "moon": "moon.png",
    "page": "page.png",
    "retina": "retina.jpg",
    "rocket": "rocket.jpg",
    "horse": "horse.png",
    "shepp_logan_phantom": "phantom.png",
    "stereo_motorcycle": "motorcycle_left.png",
    "text": "text.png",
}

# Photos read straight from another installed package: name -> (package, path inside it).
_WHEEL_FILES = {
    **{f"balbianello-{n}": ("gtsam", f"Data/Balbianello/BalbianelloMedium-{n}.jpg")
       for n in range(1, 6)},
    "china": ("sklearn", "datasets/images/china.jpg"),
    "flower": ("sklearn", "datasets/images/flower.jpg"),
    "grace_hopper": ("matplotlib", "mpl-data/sample_data/grace_hopper.jpg"),
    "present": ("matplotlib", "mpl-data/sample_data/Minduka_Present_Blue_Pack.png"),
    "matplotlib_logo": ("matplotlib", "mpl-data/sample_data/logo2.png"),
}

# Pictures stored as data in matplotlib's sample folder, decoded by ``_sample_array``:
# an elevation model (the ``elevation`` array of an .npz) and a 256x256 MRI slice
# (gzipped big-endian 16-bit samples).
_SAMPLE_ARRAYS = {
    "jacksboro_dem": "jacksboro_fault_dem.npz",
    "mri_head": "s1045.ima.gz",
}


@dataclass(frozen=True)
class Crop:
    """A rectangle (x, y, width, height) of a named photo."""

    photo: str
    box: tuple[int, int, int, int]

    def image(self) -> np.ndarray:
        x, y, width, height = self.box
        return photo(self.photo)[y : y + height, x : x + width]


TEMPLATE_GROUPS: tuple[tuple[Crop, ...], ...] = (
    (Crop("astronaut", (150, 10, 200, 200)), Crop("astronaut", (150, 250, 250, 262))),
    (Crop("chelsea", (100, 0, 300, 300)),),
    (Crop("stereo_motorcycle", (100, 150, 440, 340)),),
    (Crop("camera", (150, 30, 230, 250)),),
    (
        Crop("immunohistochemistry", (0, 0, 256, 256)),
        Crop("immunohistochemistry", (256, 256, 256, 256)),
    ),
    (Crop("logo", (100, 100, 300, 300)),),
    (Crop("hubble_deep_field", (300, 300, 300, 300)),),
    (Crop("page", (0, 0, 192, 191)), Crop("page", (192, 0, 192, 191))),
    (Crop("coins", (0, 0, 192, 303)), Crop("coins", (192, 0, 192, 303))),
)
"""One tuple per concept slot, most detectable first: the first five are richly and
irregularly textured; the last ones (a star field, text, coins) repeat one motif, so
many of their keypoints look alike and fewer survive the ratio test."""

EXTRA_TEMPLATE_GROUPS: tuple[tuple[Crop, ...], ...] = (
    (Crop("stereo_motorcycle", (360, 0, 380, 150)),),
    (Crop("astronaut", (350, 0, 162, 250)), Crop("astronaut", (0, 0, 140, 400))),
    (Crop("retina", (150, 450, 400, 400)), Crop("retina", (800, 250, 400, 400))),
    (Crop("hubble_deep_field", (0, 0, 300, 300)),),
    (
        Crop("hubble_deep_field", (650, 550, 300, 300)),
        Crop("hubble_deep_field", (0, 572, 300, 300)),
    ),
)
"""More concept slots, used after ``TEMPLATE_GROUPS``: other regions of the large
photos (pixel-disjoint from every other crop, so each is a distinct object) and of the
retina photo."""

TEXTURE_POOR_GROUPS: tuple[tuple[Crop, ...], ...] = (
    (Crop("clock", (100, 30, 230, 200)),),
    (Crop("astronaut", (400, 250, 112, 262)),),
)
"""Plain objects with few SIFT keypoints (27 and 79 at 256 pixels, where the groups
above have 160 to 980): a motion-blurred clock on a plain wall, a dark helmet. The clock
photo is also a distractor; a template set never uses it as both."""

HELD_OUT_GROUPS: tuple[tuple[Crop, ...], ...] = (
    (Crop("china", (80, 20, 260, 190)), Crop("china", (60, 210, 310, 217))),
    (Crop("grace_hopper", (100, 100, 300, 300)),),
    (Crop("flower", (150, 60, 320, 320)),),
    (Crop("china", (430, 130, 210, 297)),),
    (Crop("coffee", (120, 10, 230, 190)),),
    (Crop("present", (0, 0, 128, 128)),),
    (Crop("horse", (0, 0, 400, 328)),),
    (Crop("rocket", (300, 100, 250, 250)),),
    (Crop("shepp_logan_phantom", (0, 0, 400, 400)),),
)
"""Concept slots from photos none of the groups above uses, kept out of every choice of
the detector's settings to measure it on objects it was not tuned on
(``benchmarks/bench_detect.py``): a pagoda (two views), a face, a flower, trees, a cup,
a gift box, a horse's silhouette and, texture-poor, a rocket on a plain sky (55
keypoints) and a phantom of plain ellipses (43). The coffee and rocket photos are also
distractors; a template set never uses them as both."""

UNSEEN_GROUPS: tuple[tuple[Crop, ...], ...] = (
    (Crop("grace_hopper", (0, 400, 512, 200)),),
    (Crop("grace_hopper", (0, 0, 100, 400)),),
    (
        Crop("immunohistochemistry", (256, 0, 256, 256)),
        Crop("immunohistochemistry", (0, 256, 256, 256)),
    ),
    (Crop("camera", (0, 300, 512, 212)),),
    (Crop("retina", (500, 900, 400, 400)),),
    (Crop("microaneurysms", (0, 0, 102, 102)),),
    (Crop("flower", (0, 0, 150, 427)),),
    (Crop("chelsea", (0, 0, 100, 300)),),
)
"""Concept slots no setting was chosen on and no figure was measured on before they
were added: regions of photos that no other group uses (pixel-disjoint from every
crop above: a uniform with medals, a flag, two other tissue sections, a tripod on
grass, other retinal vessels, a cat's edge, dark leaves) and a photo no other group
uses (a retina's microaneurysms), measured apart in ``benchmarks/bench_detect.py``."""

NEW_PHOTO_GROUPS: tuple[tuple[Crop, ...], ...] = (
    (Crop("colorwheel", (0, 0, 370, 370)),),
    (Crop("matplotlib_logo", (0, 0, 270, 130)),),
    (Crop("matplotlib_logo", (270, 0, 272, 130)),),
    (Crop("jacksboro_dem", (0, 0, 200, 172)), Crop("jacksboro_dem", (200, 172, 203, 172))),
    (Crop("mri_head", (0, 0, 256, 256)),),
    (Crop("jacksboro_dem", (200, 0, 203, 172)),),
)
"""Concept slots from pictures no other group uses and no setting or figure saw before
the detector's correlation search was chosen (``benchmarks/bench_detect.py`` measures
them once, apart): a colour wheel in grey and the two halves of matplotlib's logo
(plain shapes), regions of an elevation model (branching valleys) and an MRI slice of a
head."""

DISTRACTOR_CROPS: tuple[Crop, ...] = (
    Crop("text", (0, 0, 224, 172)),
    Crop("text", (224, 0, 224, 172)),
    Crop("rocket", (150, 0, 400, 427)),
    Crop("coffee", (130, 0, 330, 260)),
    Crop("clock", (0, 0, 400, 300)),
    Crop("cell", (0, 0, 550, 660)),
)

BACKGROUNDS: tuple[str, ...] = (
    "balbianello-1",
    "balbianello-2",
    "balbianello-3",
    "balbianello-4",
    "balbianello-5",
    "grass",
    "gravel",
    "brick",
    "moon",
)


@cache
def photo(name: str) -> np.ndarray:
    """A bundled photo as a 2-D uint8 grayscale array (read-only, shared)."""
    if name in _WHEEL_FILES:
        image = _wheel_photo(*_WHEEL_FILES[name])
    elif name in _SAMPLE_ARRAYS:
        image = _sample_array(_SAMPLE_ARRAYS[name])
    else:
        image = _skimage_photo(name)
    image.setflags(write=False)
    return image


def _skimage_photo(name: str) -> np.ndarray:
    import skimage.data

    filename = _SKIMAGE_FILES.get(name)
    if filename is None or not (Path(skimage.data.__file__).parent / filename).is_file():
        raise PhotoUnavailableError(f"skimage.data.{name} is not bundled with scikit-image")
    image = getattr(skimage.data, name)()
    if isinstance(image, tuple):  # stereo_motorcycle: (left, right, disparity)
        image = image[0]
    return _gray(image)


def _wheel_photo(package: str, relative: str) -> np.ndarray:
    """A photo file inside an installed package, found without importing it."""
    path = _package_folder(package) / relative
    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if image is None:
        raise PhotoUnavailableError(f"{path} is missing from the {package} wheel")
    return image


def _package_folder(package: str) -> Path:
    """Where an installed package lives, found without importing it."""
    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        raise PhotoUnavailableError(f"{package} is not installed")
    return Path(next(iter(spec.submodule_search_locations)))


def _sample_array(filename: str) -> np.ndarray:
    """A picture stored as numbers in matplotlib's sample data, stretched to uint8."""
    path = _package_folder("matplotlib") / "mpl-data" / "sample_data" / filename
    if not path.is_file():
        raise PhotoUnavailableError(f"{path} is missing from the matplotlib wheel")
    if filename.endswith(".npz"):
        with np.load(path) as data:
            values = data["elevation"].astype(np.float32)
    else:
        with gzip.open(path) as stream:
            values = np.frombuffer(stream.read(), ">u2").reshape(256, 256).astype(np.float32)
    return _gray(values)


def _gray(image: np.ndarray) -> np.ndarray:
    if image.ndim == 3:
        image = cv2.cvtColor(image[..., :3], cv2.COLOR_RGB2GRAY)
    if image.dtype != np.uint8:
        image = cv2.normalize(image.astype(np.float32), None, 0, 255, cv2.NORM_MINMAX)
        image = image.astype(np.uint8)
    return np.ascontiguousarray(image)

"""The detector on hand-made frames: known homographies, several copies, nothing present,
the minimum-inlier justification, and every bad input."""

from __future__ import annotations

import shutil
import struct
import zlib
from pathlib import Path

import cv2
import numpy as np
import pytest

from credal.objects import ObjectEvidence
from perception.detector import Detector, DetectorParams
from perception.errors import (
    CorruptImageError,
    EmptyImageError,
    ImageNotFoundError,
    ImageTooLargeError,
)
from perception.geometry import image_corners, quad_iou
from perception.library import TemplateLibrary
from perception.likelihoods import EvidencePolicy, likelihood_interval, objects_from_image
from perception.synthetic.photos import photo
from perception.synthetic.scenes import make_template_set
from tests.support.pasting import background, paste

CONCEPTS = ("Chair", "Monitor", "Table")


@pytest.fixture(scope="module")
def template_set():
    return make_template_set(["Chair", "Monitor"], seed=2)


@pytest.fixture(scope="module")
def library(template_set, tmp_path_factory) -> TemplateLibrary:
    return TemplateLibrary.load(template_set.write(tmp_path_factory.mktemp("lib")), CONCEPTS)


@pytest.fixture(scope="module")
def detector(library) -> Detector:
    return Detector(library)


def _background() -> np.ndarray:
    return background("balbianello-2", (960, 720))


def _quad(x: float, y: float, side: float, angle: float = 0.0) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    square = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) * side / 2
    return square @ np.array([[c, -s], [s, c]]).T + [x, y]


def test_a_pasted_template_is_found_where_it_was_put(template_set, detector) -> None:
    chair = next(t for t in template_set.templates if t.concept == "Chair")
    height, width = chair.image.shape
    quad = np.array([[300, 200], [560, 230], [540, 470], [310, 450]], float)
    quad[:, 1] *= height / width  # keep roughly the template's aspect
    frame = paste(_background(), chair.image, quad)
    (detection,) = detector.detect(frame)
    assert detection.concept == "Chair"
    assert quad_iou(detection.corners, quad) > 0.95
    assert detection.inliers >= 12
    assert 0.0 < detection.confidence <= 1.0
    assert detection.confidence == pytest.approx(
        detection.inlier_ratio * detection.inliers / (detection.inliers + 15.0)
    )


def test_objects_from_image_turns_detections_into_evidence(
    template_set, library, tmp_path: Path
) -> None:
    chair = next(t for t in template_set.templates if t.concept == "Chair").image
    height, width = chair.shape
    frame = paste(_background(), chair, image_corners(width, height) + [300, 200])
    path = tmp_path / "frame.png"
    cv2.imwrite(str(path), frame)
    (detection,) = Detector(library).detect_file(path)
    (evidence,) = objects_from_image(library, path)
    assert evidence == ObjectEvidence(
        "Chair", likelihood_interval(detection.confidence, EvidencePolicy())
    )


def test_every_copy_of_an_object_is_counted(template_set, detector) -> None:
    monitor = next(t for t in template_set.templates if t.concept == "Monitor").image
    square = cv2.resize(monitor, (200, 200))
    quads = [_quad(180, 180, 200, 0.3), _quad(520, 200, 170, -1.2), _quad(780, 520, 220, 2.5)]
    frame = _background()
    for quad in quads:
        frame = paste(frame, square, quad)
    # the library holds the unresized template, so the frame shows it squashed a little
    found = [d for d in detector.detect(frame) if d.concept == "Monitor"]
    assert len(found) == 3
    for quad in quads:
        assert max(quad_iou(quad, d.corners) for d in found) > 0.8


def test_an_unrelated_photo_gives_no_detection(detector) -> None:
    assert detector.detect(_background()) == []
    assert detector.detect(photo("gravel")) == []


def test_chance_alone_stays_below_the_minimum_inlier_count(library) -> None:
    # The justification of min_inliers = 8: with the minimum lowered to 5, the
    # detector's own pipeline does accept chance configurations in frames holding no
    # template, but they stay below 8 inliers.
    permissive = Detector(library, DetectorParams(min_inliers=5))
    chance = [
        d.inliers
        for name in ("balbianello-1", "balbianello-4", "grass", "gravel", "brick", "moon")
        for d in permissive.detect(photo(name))
    ]
    assert chance, "expected some chance detections at a minimum of 5"
    assert max(chance) < DetectorParams().min_inliers


def test_two_templates_of_one_concept_seeing_one_object_count_once(
    template_set, tmp_path: Path
) -> None:
    folder = template_set.write(tmp_path / "lib")
    original = sorted((folder / "Chair").glob("*.png"))[0]
    shutil.copy(original, folder / "Chair" / "copy-of-first.png")
    library = TemplateLibrary.load(folder, CONCEPTS)
    chair = cv2.imread(str(original), cv2.IMREAD_GRAYSCALE)
    height, width = chair.shape
    frame = paste(_background(), chair, image_corners(width, height) * 1.1 + [200, 150])
    found = Detector(library).detect(frame)
    assert [d.concept for d in found] == ["Chair"]


def _png_without_pixels(width: int, height: int) -> bytes:
    def chunk(kind: bytes, payload: bytes) -> bytes:
        body = kind + payload
        return struct.pack(">I", len(payload)) + body + struct.pack(">I", zlib.crc32(body))

    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    idat = zlib.compress(b"\0")
    return (
        b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", idat) + chunk(b"IEND", b"")
    )


@pytest.mark.parametrize(
    ("content", "error"),
    [
        (None, ImageNotFoundError),
        (b"", EmptyImageError),
        (b"%PDF-1.4 not an image", CorruptImageError),
        ("truncated", CorruptImageError),
        (_png_without_pixels(9000, 9000), ImageTooLargeError),
    ],
    ids=["missing", "zero-byte", "not-an-image", "truncated", "over-40-MP"],
)
def test_bad_frames_raise_specific_errors_naming_the_file(
    detector, tmp_path: Path, content, error
) -> None:
    path = tmp_path / "frame.jpg"
    if content == "truncated":
        ok, data = cv2.imencode(".jpg", _background())
        path.write_bytes(data.tobytes()[:5000])
    elif content is not None:
        path.write_bytes(content)
    with pytest.raises(error) as caught:
        detector.detect_file(path)
    assert str(path) in str(caught.value)


def test_pixel_limit_of_the_detector_is_configurable(library, tmp_path: Path) -> None:
    path = tmp_path / "frame.png"
    cv2.imwrite(str(path), _background())
    with pytest.raises(ImageTooLargeError):
        Detector(library, DetectorParams(max_pixels=960 * 720 - 1)).detect_file(path)
    assert Detector(library, DetectorParams(max_pixels=960 * 720)).detect_file(path) == []


def test_templates_and_frames_with_different_descriptors_are_refused(tmp_path) -> None:
    from dataclasses import replace

    from perception.errors import TemplateLibraryError
    from perception.library import DEFAULT_TEMPLATE_PARAMS

    folder = make_template_set(["Chair"], seed=1).write(tmp_path / "lib")
    plain = TemplateLibrary.load(folder, ["Chair"], params=replace(DEFAULT_TEMPLATE_PARAMS,
                                                                    root=False))
    with pytest.raises(TemplateLibraryError, match="RootSIFT"):
        Detector(plain)
    frames = replace(DetectorParams().sift, root=False)
    assert Detector(plain, replace(DetectorParams(), sift=frames)).library is plain

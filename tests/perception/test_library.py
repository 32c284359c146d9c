"""Template library: folder layout rules, errors naming the culprit, and the feature cache."""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

import perception.library as library_module
from perception.cache import FeatureCache, cache_key
from perception.confirmation import THUMBNAIL_SIDE
from perception.errors import (
    CorruptImageError,
    EmptyTemplateFolderError,
    TemplateLibraryError,
    UnknownConceptError,
)
from perception.features import SiftParams, compute_features
from perception.library import (
    CACHE_DIR_NAME,
    DEFAULT_TEMPLATE_PARAMS,
    MIN_KEYPOINTS,
    TemplateLibrary,
)
from perception.synthetic.photos import TEXTURE_POOR_GROUPS
from perception.synthetic.scenes import make_template_set

KNOWN = ("Chair", "Monitor", "Table")


@pytest.fixture(scope="module")
def template_set():
    return make_template_set(["Chair", "Monitor"], seed=5, template_side=160)


@pytest.fixture
def folder(tmp_path: Path, template_set) -> Path:
    return template_set.write(tmp_path / "templates")


@pytest.fixture
def count_sift(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Counts how many images the library really describes (cache misses)."""
    calls: list[int] = []

    def counting(gray: np.ndarray, params: SiftParams):
        calls.append(1)
        return compute_features(gray, params)

    monkeypatch.setattr(library_module, "compute_features", counting)
    return calls


def test_loads_one_template_per_image_with_its_concept(folder: Path, template_set) -> None:
    library = TemplateLibrary.load(folder, KNOWN)
    expected = sorted((t.concept, f"{t.name}.png") for t in template_set.templates)
    assert sorted((t.concept, t.path.name) for t in library.templates) == expected
    assert set(library.concepts) == {"Chair", "Monitor"}
    for template, image in zip(
        sorted(library.templates, key=lambda t: t.path.name),
        sorted(template_set.templates, key=lambda t: t.name),
        strict=True,
    ):
        height, width = image.image.shape
        assert (template.features.width, template.features.height) == (width, height)
        np.testing.assert_allclose(template.corners[2], [width - 0.5, height - 0.5])


def test_features_are_computed_once_then_read_from_the_cache(
    folder: Path, count_sift: list[int]
) -> None:
    first = TemplateLibrary.load(folder, KNOWN)
    misses = len(count_sift)
    assert misses == len(first.templates)
    assert len(list((folder / CACHE_DIR_NAME).glob("*.npz"))) == misses
    second = TemplateLibrary.load(folder, KNOWN)
    assert len(count_sift) == misses  # no image was described again
    for a, b in zip(first.templates, second.templates, strict=True):
        np.testing.assert_array_equal(a.features.descriptors, b.features.descriptors)
        np.testing.assert_array_equal(a.features.points, b.features.points)


def test_a_changed_template_is_described_again(folder: Path, count_sift: list[int]) -> None:
    TemplateLibrary.load(folder, KNOWN)
    before = len(count_sift)
    path = sorted((folder / "Chair").glob("*.png"))[0]
    cv2.imwrite(str(path), cv2.flip(cv2.imread(str(path), cv2.IMREAD_GRAYSCALE), 1))
    library = TemplateLibrary.load(folder, KNOWN)
    assert len(count_sift) == before + 1
    changed = next(t for t in library.templates if t.path == path)
    assert changed.features.descriptors.shape[0] > 0


def test_changed_sift_parameters_miss_the_cache(folder: Path, count_sift: list[int]) -> None:
    library = TemplateLibrary.load(folder, KNOWN)
    before = len(count_sift)
    TemplateLibrary.load(folder, KNOWN, params=SiftParams(contrast_threshold=0.05))
    assert len(count_sift) == before + len(library.templates)


@pytest.mark.parametrize(
    "damage",
    [
        lambda p: p.write_bytes(p.read_bytes()[:100]),  # truncated write
        lambda p: p.write_bytes(b"not a zip file at all"),  # foreign content
        lambda p: np.savez(p.open("wb"), points=np.zeros((3, 2))),  # missing arrays
        lambda p: np.savez(  # arrays of the wrong shape
            p.open("wb"),
            points=np.zeros((3, 2), np.float32),
            descriptors=np.zeros((2, 128), np.float32),
            size=np.array([10, 10]),
        ),
    ],
    ids=["truncated", "garbage", "missing-arrays", "wrong-shape"],
)
def test_corrupt_cache_entries_are_recomputed(folder: Path, count_sift: list[int], damage) -> None:
    original = TemplateLibrary.load(folder, KNOWN)
    entries = sorted((folder / CACHE_DIR_NAME).glob("*.npz"))
    damage(entries[0])
    before = len(count_sift)
    again = TemplateLibrary.load(folder, KNOWN)
    assert len(count_sift) == before + 1
    for a, b in zip(original.templates, again.templates, strict=True):
        np.testing.assert_array_equal(a.features.descriptors, b.features.descriptors)
    # ... and the entry was repaired
    TemplateLibrary.load(folder, KNOWN)
    assert len(count_sift) == before + 1


def test_cache_key_depends_on_bytes_and_parameters() -> None:
    params = SiftParams()
    assert cache_key(b"abc", params) == cache_key(b"abc", SiftParams())
    assert cache_key(b"abc", params) != cache_key(b"abd", params)
    assert cache_key(b"abc", params) != cache_key(b"abc", SiftParams(sigma=1.5))


def test_an_unwritable_cache_only_costs_time(folder: Path, tmp_path: Path) -> None:
    blocker = tmp_path / "blocker"
    blocker.write_text("a file where the cache directory should be")
    library = TemplateLibrary.load(folder, KNOWN, cache_dir=blocker / "cache")
    assert len(library.templates) >= 2
    assert FeatureCache(blocker / "cache").get("0" * 64) is None


def test_unknown_concept_folder_is_named_with_the_known_ones(folder: Path) -> None:
    (folder / "Chair").rename(folder / "Chiar")
    with pytest.raises(UnknownConceptError) as caught:
        TemplateLibrary.load(folder, KNOWN)
    message = str(caught.value)
    assert "'Chiar'" in message and str(folder / "Chiar") in message
    assert "Chair, Monitor, Table" in message
    assert caught.value.concept == "Chiar"


def test_without_known_concepts_any_folder_name_is_accepted(folder: Path) -> None:
    (folder / "Chair").rename(folder / "Anything")
    assert "Anything" in TemplateLibrary.load(folder, None).concepts


def test_concept_folder_without_images_is_an_error_naming_it(folder: Path) -> None:
    (folder / "Table").mkdir()
    (folder / "Table" / "notes.txt").write_text("not an image")
    with pytest.raises(EmptyTemplateFolderError, match=r"Table: no template images for 'Table'"):
        TemplateLibrary.load(folder, KNOWN)


def test_library_folder_without_concepts_is_an_error(tmp_path: Path) -> None:
    (tmp_path / "empty").mkdir()
    with pytest.raises(EmptyTemplateFolderError, match="no concept sub-folders"):
        TemplateLibrary.load(tmp_path / "empty", KNOWN)


def test_missing_library_folder_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(TemplateLibraryError, match="does not exist"):
        TemplateLibrary.load(tmp_path / "nowhere", KNOWN)


def test_image_outside_any_concept_folder_is_an_error(folder: Path) -> None:
    stray = folder / "stray.png"
    shutil.copy(sorted((folder / "Chair").glob("*.png"))[0], stray)
    with pytest.raises(TemplateLibraryError, match="inside a sub-folder") as caught:
        TemplateLibrary.load(folder, KNOWN)
    assert caught.value.path == stray


def test_corrupt_template_image_is_named(folder: Path) -> None:
    bad = folder / "Monitor" / "broken.png"
    bad.write_bytes(b"\x89PNG\r\n\x1a\n truncated")
    with pytest.raises(CorruptImageError) as caught:
        TemplateLibrary.load(folder, KNOWN)
    assert caught.value.path == bad


def test_texture_poor_templates_are_kept_and_warned_about_by_name_count_and_minimum(
    folder: Path,
) -> None:
    flat = folder / "Monitor" / "flat.png"
    cv2.imwrite(str(flat), np.full((120, 120), 128, np.uint8))
    clock = folder / "Table" / "clock.png"
    clock.parent.mkdir()
    cv2.imwrite(str(clock), TEXTURE_POOR_GROUPS[0][0].image())
    for _ in range(2):  # described, then read from the cache: the same warnings
        library = TemplateLibrary.load(folder, KNOWN)
        by_path = {t.path: t for t in library.templates}
        assert set(by_path) >= {flat, clock}  # the library still builds, with both
        clock_keypoints = len(compute_features(cv2.imread(str(clock), cv2.IMREAD_GRAYSCALE),
                                               DEFAULT_TEMPLATE_PARAMS))
        assert 0 < clock_keypoints < MIN_KEYPOINTS
        assert [(w.path, w.keypoints, w.minimum) for w in library.warnings] == [
            (flat, 0, MIN_KEYPOINTS), (clock, clock_keypoints, MIN_KEYPOINTS)]
        assert str(library.warnings[1]).startswith(
            f"{clock}: only {clock_keypoints} SIFT keypoints, fewer than the minimum of "
            f"{MIN_KEYPOINTS}")
        assert {p for p, t in by_path.items() if t.texture_poor} == {flat, clock}
        assert all(len(t.features) >= MIN_KEYPOINTS for t in library.templates
                   if not t.texture_poor)


def test_the_minimum_is_a_setting(folder: Path) -> None:
    library = TemplateLibrary.load(folder, KNOWN)
    fewest = min(len(t.features) for t in library.templates)
    assert TemplateLibrary.load(folder, KNOWN, min_keypoints=fewest).warnings == ()
    stricter = TemplateLibrary.load(folder, KNOWN, min_keypoints=fewest + 1)
    assert [w.keypoints for w in stricter.warnings] == [fewest]


def test_each_template_keeps_a_thumbnail_of_its_image(folder: Path, template_set) -> None:
    for _ in range(2):  # described, then read from the cache
        library = TemplateLibrary.load(folder, KNOWN)
        for template in library.templates:
            image = next(t.image for t in template_set.templates if t.name == template.path.stem)
            small = template.thumbnail
            assert small.dtype == np.uint8 and max(small.shape) == THUMBNAIL_SIDE
            height, width = image.shape
            assert small.shape[1] / small.shape[0] == pytest.approx(width / height, rel=0.05)
            # the thumbnail is the image: its enlargement correlates with it
            grown = cv2.resize(small, (width, height), interpolation=cv2.INTER_LINEAR)
            assert np.corrcoef(grown.ravel(), image.ravel())[0, 1] > 0.8

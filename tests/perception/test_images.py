"""Reading frames and templates: good images decode exactly, bad ones raise the specific
error naming the file."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import cv2
import numpy as np
import pytest

from perception.errors import (
    CorruptImageError,
    EmptyImageError,
    ImageNotFoundError,
    ImageTooLargeError,
    PerceptionError,
)
from perception.images import read_gray

RNG = np.random.default_rng(3)
PICTURE = RNG.integers(0, 256, (60, 80), dtype=np.uint8)


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _encoded(suffix: str, image: np.ndarray = PICTURE) -> bytes:
    ok, data = cv2.imencode(suffix, image)
    assert ok
    return data.tobytes()


def _chunk(kind: bytes, payload: bytes) -> bytes:
    body = kind + payload
    return struct.pack(">I", len(payload)) + body + struct.pack(">I", zlib.crc32(body))


def _png_without_pixels(width: int, height: int) -> bytes:
    """A well-formed PNG claiming ``width`` x ``height`` whose pixel data is 3 bytes."""
    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + _chunk(b"IHDR", header)
        + _chunk(b"IDAT", zlib.compress(b"\0\0\0"))
        + _chunk(b"IEND", b"")
    )


def test_png_round_trips_exactly(tmp_path: Path) -> None:
    path = _write(tmp_path / "frame.png", _encoded(".png"))
    np.testing.assert_array_equal(read_gray(path), PICTURE)


def test_colour_is_converted_with_the_standard_luma_weights(tmp_path: Path) -> None:
    colour = np.zeros((4, 4, 3), np.uint8)
    colour[..., 2] = 200  # OpenCV writes BGR: this is pure red
    gray = read_gray(_write(tmp_path / "red.png", _encoded(".png", colour)))
    # ITU-R 601: Y = 0.299 R + 0.587 G + 0.114 B
    assert np.all(np.abs(gray.astype(int) - round(0.299 * 200)) <= 1)


def test_sixteen_bit_images_are_rescaled_not_clipped(tmp_path: Path) -> None:
    deep = np.array([[0, 257 * 128, 65535]], dtype=np.uint16)
    gray = read_gray(_write(tmp_path / "deep.png", _encoded(".png", deep)))
    assert gray.tolist() == [[0, 128, 255]]


@pytest.mark.parametrize(
    ("make", "error", "reason"),
    [
        (lambda d: d / "absent.png", ImageNotFoundError, "no such file"),
        (lambda d: d, ImageNotFoundError, "not a regular file"),
        (lambda d: _write(d / "empty.png", b""), EmptyImageError, "0 bytes"),
        (lambda d: _write(d / "notes.png", b"just some text\n"), CorruptImageError, "format"),
        (
            lambda d: _write(d / "cut.png", _encoded(".png")[:-40]),
            CorruptImageError,
            "truncated",
        ),
        (
            lambda d: _write(d / "cut.jpg", _encoded(".jpg")[: len(_encoded(".jpg")) // 2]),
            CorruptImageError,
            "truncated",
        ),
    ],
    ids=["missing", "directory", "zero-byte", "not-an-image", "truncated-png", "truncated-jpeg"],
)
def test_bad_files_raise_a_specific_error_naming_the_file(
    tmp_path: Path, make, error: type[PerceptionError], reason: str
) -> None:
    path = make(tmp_path)
    with pytest.raises(error) as caught:
        read_gray(path)
    assert str(path) in str(caught.value)
    assert reason in str(caught.value)
    assert isinstance(caught.value, ValueError)


def test_pixel_limit_is_checked_from_the_header_before_decoding(tmp_path: Path) -> None:
    # The file holds almost no pixel data: decoding it would fail as truncated, so
    # "too large" can only come from the header, before any decoding.
    path = _write(tmp_path / "huge.png", _png_without_pixels(8000, 8000))
    with pytest.raises(ImageTooLargeError, match="8000x8000 = 64000000 pixels exceeds the limit"):
        read_gray(path)
    with pytest.raises(CorruptImageError, match="truncated"):
        read_gray(path, max_pixels=8000 * 8000)


def test_pixel_limit_is_configurable(tmp_path: Path) -> None:
    path = _write(tmp_path / "frame.png", _encoded(".png"))  # 80 x 60 = 4800 pixels
    assert read_gray(path, max_pixels=4800).shape == (60, 80)
    with pytest.raises(ImageTooLargeError, match="4800 pixels exceeds the limit of 4799"):
        read_gray(path, max_pixels=4799)

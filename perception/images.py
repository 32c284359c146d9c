"""Reading image files into grayscale arrays, refusing bad files with a specific error.

Pillow does the decoding because it can (a) read the pixel size from the header before
decoding, so an oversized image is refused without allocating it, and (b) report a
truncated file as an error, where OpenCV's ``imdecode`` silently returns a half-grey
picture for a cut-off JPEG.
"""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import numpy as np
from PIL import Image, ImageOps, UnidentifiedImageError

from perception.errors import (
    CorruptImageError,
    EmptyImageError,
    ImageError,
    ImageNotFoundError,
    ImageTooLargeError,
)
from perception.limits import DEFAULT_MAX_PIXELS

_SIXTEEN_BIT_MODES = frozenset({"I;16", "I;16L", "I;16B", "I;16N", "I"})


def read_bytes(path: str | Path) -> bytes:
    """The raw bytes of an image file; a missing, unreadable or empty file is an error."""
    path = Path(path)
    if not path.exists():
        raise ImageNotFoundError(path, "no such file")
    if not path.is_file():
        raise ImageNotFoundError(path, "not a regular file")
    try:
        data = path.read_bytes()
    except OSError as error:
        raise ImageError(path, f"cannot read: {error.strerror or error}") from error
    if not data:
        raise EmptyImageError(path, "empty file (0 bytes)")
    return data


def decode_gray(
    data: bytes, source: str | Path, max_pixels: int = DEFAULT_MAX_PIXELS
) -> np.ndarray:
    """Decode image bytes to a 2-D uint8 array; ``source`` only names the file in errors."""
    if not data:
        raise EmptyImageError(source, "empty file (0 bytes)")
    with warnings.catch_warnings():
        # Our own pixel limit decides; Pillow's bomb warning would only be noise.
        warnings.simplefilter("ignore", Image.DecompressionBombWarning)
        try:
            image = Image.open(io.BytesIO(data))
        except Image.DecompressionBombError as error:
            raise ImageTooLargeError(source, str(error)) from error
        except UnidentifiedImageError as error:
            raise CorruptImageError(source, "not an image in a known format") from error
        except (OSError, SyntaxError, ValueError) as error:
            raise CorruptImageError(source, f"corrupt image header ({error})") from error
        width, height = image.size
        if width * height > max_pixels:
            raise ImageTooLargeError(
                source,
                f"{width}x{height} = {width * height} pixels exceeds the limit of {max_pixels}",
            )
        try:
            image.load()
        except (OSError, SyntaxError, ValueError, EOFError) as error:
            raise CorruptImageError(source, f"truncated or corrupt image data ({error})") from error
    return _to_gray_uint8(ImageOps.exif_transpose(image))


def read_gray(path: str | Path, max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """Read an image file as a 2-D uint8 grayscale array, or raise a specific ``ImageError``."""
    return decode_gray(read_bytes(path), path, max_pixels)


def _to_gray_uint8(image: Image.Image) -> np.ndarray:
    """Grayscale uint8; 16-bit images are rescaled rather than clipped at 255."""
    if image.mode in _SIXTEEN_BIT_MODES:
        values = np.asarray(image, dtype=np.float64) / 257.0
        return np.clip(np.rint(values), 0, 255).astype(np.uint8)
    return np.asarray(image.convert("L"), dtype=np.uint8)

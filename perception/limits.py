"""Limits on the images perception decodes, in a module that imports nothing heavy.

The command line's ``--help`` and the service's settings name these defaults without
loading Pillow, numpy or OpenCV.
"""

DEFAULT_MAX_PIXELS = 40_000_000
"""Largest accepted image (width x height), 40 MP: larger than any camera frame we
expect, small enough that decoding cannot exhaust memory (a 40 MP RGB image is 120 MB)."""

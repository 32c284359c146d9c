"""The error of offline labeling: input or output that the labeling run cannot use."""

from __future__ import annotations


class LabelingError(ValueError):
    """A labeling run that cannot start or continue; the message says where and why."""

"""The error of offline labeling: input or output that the labeling run cannot use."""

from __future__ import annotations

from ontology.errors import InputError


class LabelingError(InputError):
    """A labeling run that cannot start or continue; the message says where and why. The
    root of offline labeling's errors: all of them are its input's."""

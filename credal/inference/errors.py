"""Errors of the inference engines: each names the node or the limit involved."""

from __future__ import annotations

from credal.errors import CredalError
from ontology.errors import InputError


class InferenceError(CredalError, InputError):
    """A query that an engine cannot answer."""


class ImpossibleEvidenceError(InferenceError):
    """Evidence of probability zero under some distribution of the credal set.

    Conditional bounds P(X | e) are only defined here when every extreme point gives the
    evidence a positive probability (the lower probability of e is positive).
    """


class NetworkTooLargeError(InferenceError):
    """A network beyond what an exact engine enumerates in reasonable time and memory."""


class OutOfTime(InferenceError):
    """An exact engine that did not finish within its time (or memory) budget."""

"""Inference on binary credal networks: L2U message passing and an exact vertex oracle.

Every engine has the same shape: ``Engine(network).query(evidence) -> Result``, compiling
the network once at construction so that repeated queries only do array work.
"""

from credal.inference.dispatch import infer
from credal.inference.errors import (
    ImpossibleEvidenceError,
    InferenceError,
    NetworkTooLargeError,
    OutOfTime,
)
from credal.inference.exact import Exact
from credal.inference.l2u import L2U

__all__ = [
    "L2U",
    "Exact",
    "ImpossibleEvidenceError",
    "InferenceError",
    "NetworkTooLargeError",
    "OutOfTime",
    "infer",
]

"""Topological particle map: per-particle graph and Gaussian pose posterior (relinearised
by gtsam iSAM2), Dirichlet region labels with credal priors, proposals, resampling,
region segmentation, datasets.

``TopologicalMap`` (``mapping.topological_map``) is the entry point; it is imported on
first use so that ``mapping.dataset`` can be used without loading gtsam.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from mapping.topological_map import TopologicalMap

__all__ = ["TopologicalMap"]


def __getattr__(name: str) -> Any:
    if name == "TopologicalMap":
        from mapping.topological_map import TopologicalMap

        return TopologicalMap
    raise AttributeError(f"module 'mapping' has no attribute {name!r}")

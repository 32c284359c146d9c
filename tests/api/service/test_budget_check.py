"""The grounding budget's check of an observation's objects (``Classifier.check_budget``)
keeps each object set's cost per ontology version: the kept cost must be the one
``classification_cost`` computes, refusals must name the limit every time, and an
unknown label must be refused every time, never served from what was kept."""

from __future__ import annotations

from pathlib import Path

import pytest

from api.service.classifier import evidence_key
from api.service.errors import BadRequest
from api.service.limits import Limits
from api.service.services import Services
from api.service.settings import Settings
from credal.classify import classification_cost
from credal.objects import ObjectEvidence


def opened(data: Path, budget: int) -> Services:
    return Services.open(Settings(data_dir=data, token="t" * 32, load_sample=False,
                                  limits=Limits(max_grounding_nodes=budget)))


def test_a_kept_cost_refuses_and_admits_as_the_bound_computed_anew(tmp_path: Path) -> None:
    small, large = {"Chair": 1}, {label: 1 for label in ("Chair", "Table", "Monitor",
                                                          "Cabinet", "Door", "Board")}
    probe = opened(tmp_path / "probe", 10**9)
    ontology = probe.knowledge.current.ontology
    small_nodes = classification_cost(ontology, small).nodes
    large_nodes = classification_cost(ontology, large).nodes
    probe.close()
    assert small_nodes < large_nodes
    services = opened(tmp_path / "data", (small_nodes + large_nodes) // 2)
    try:
        for _ in range(3):  # the first check computes, the later ones read what was kept
            services.classifier.check_budget(small, "these objects")
            with pytest.raises(BadRequest, match=f"these objects would ground up to "
                                                 f"{large_nodes} network nodes"):
                services.classifier.check_budget(large, "these objects")
        with pytest.raises(BadRequest, match="the objects detected"):
            services.classifier.check_budget(large, "the objects detected")
    finally:
        services.close()


def test_an_unknown_label_is_refused_every_time(tmp_path: Path) -> None:
    services = opened(tmp_path / "data", Limits().max_grounding_nodes)
    try:
        for _ in range(2):
            with pytest.raises(BadRequest, match="Chiar"):
                services.classifier.check_budget({"Chiar": 1}, "these objects")
    finally:
        services.close()


def test_evidence_keys_are_equal_exactly_for_equal_groundings() -> None:
    assert evidence_key({"Chair": 2, "Table": 1}) == evidence_key({"Table": 1, "Chair": 2})
    assert evidence_key({"Chair": 2}) != evidence_key({"Chair": 1})
    sure, soft = ObjectEvidence("Chair", None), ObjectEvidence("Chair", (1.5, 2.0))
    assert evidence_key([sure, soft]) == evidence_key([soft, sure])
    assert evidence_key([sure, soft]) != evidence_key([sure, sure])
    assert evidence_key([soft]) != evidence_key([ObjectEvidence("Chair", (1.5, 2.5))])

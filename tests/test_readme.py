"""The README's examples stay true: its ontology example is a valid ontology, and the
classification it shows is what the command prints."""

from __future__ import annotations

import pytest

from ontology import default_ontology, parse
from tests.support import ROOT

README = (ROOT / "README.md").read_text(encoding="utf-8")


def indented_block_after(marker: str) -> str:
    """The first indented (code) block after ``marker``."""
    rest = README[README.index(marker):]
    start = rest.index("\n    ") + 1
    lines = []
    for line in rest[start:].splitlines():
        if not line.startswith("    "):
            break
        lines.append(line[4:])
    return "\n".join(lines)


def test_the_ontology_example_is_valid() -> None:
    example = parse(indented_block_after("### Ontology files"), "README.md")
    assert "Desk" in example.definitions and example.prior("Environment") is not None


def test_the_classify_example_matches_the_classifier() -> None:
    from credal.classify import classify

    shown = indented_block_after("### Classifying a place").splitlines()
    assert shown[0].startswith("$ credalmap classify --objects ")
    counts = dict(item.split("=") for item in shown[0].split("--objects ")[1].split(","))
    result = classify(default_ontology(), {k: int(v) for k, v in counts.items()})
    for line in shown[2:]:
        concept, lower, upper = line.split()
        bounds = pytest.approx((float(lower), float(upper)), abs=5e-5)
        assert result.intervals[concept] == bounds, concept

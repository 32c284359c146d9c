"""Concept expressions hash by value, once each, and travel between processes intact."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path

from ontology import parse_concept

ROOT = Path(__file__).resolve().parents[2]
TEXT = "Room and not some contains.(Chair or only near.Desk)"


def test_equal_expressions_hash_alike_before_and_after_their_hash_is_kept() -> None:
    one, other = parse_concept(TEXT), parse_concept(TEXT)
    first = hash(one)
    assert hash(one) == first == hash(other) and one == other
    assert {one: 1}[other] == 1


def test_a_pickled_expression_hashes_as_the_same_expression_parsed_in_another_process(
) -> None:
    """Strings hash differently in every process: a kept hash must not travel."""
    concept = parse_concept(TEXT)
    hash(concept)  # kept on the instance now
    check = (
        "import pickle, sys\n"
        "from ontology import parse_concept\n"
        "concept = pickle.loads(sys.stdin.buffer.read())\n"
        f"print(hash(concept) == hash(parse_concept({TEXT!r})), "
        f"{{parse_concept({TEXT!r}): 1}}.get(concept))\n"
    )
    env = dict(os.environ, PYTHONHASHSEED="12345", PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-c", check], input=pickle.dumps(concept),
                          capture_output=True, env=env, check=True, cwd=ROOT)
    assert done.stdout.split() == [b"True", b"1"]

"""UAI evidence files: both documented forms parse; malformed files name the position."""

from __future__ import annotations

from pathlib import Path

import pytest

from credal.network import CredalNetwork, Evidence
from credal.readwrite import EvidenceFormatError, evidence, uai

# Three variables listed child-first, so node indices differ from UAI ids.
NETWORK = uai.loads(
    "INTERVAL\n3\n2 2 2\n3\n2 2 0\n1 1\n2 1 2\n"
    "4\n0.5 0.5 0.5 0.5 0.2 0.2 0.8 0.8\n"
    "2\n0.6 0.6 0.4 0.4\n"
    "4\n0.9 0.9 0.1 0.1 0.3 0.3 0.7 0.7\n"
)


def observed_by_uai_id(found: Evidence) -> dict[str, int]:
    return {NETWORK.nodes[node].name: value for node, value in found.hard.items()}


def test_network_order_differs_from_uai_numbering() -> None:
    assert NETWORK.names() == ["1", "2", "0"]


@pytest.mark.parametrize(
    "text",
    [
        "2 0 1 2 0",
        "2\n0 1\n2 0\n",  # line breaks carry no meaning
        "1\n2 0 1 2 0\n",  # the older multi-sample form with one sample
        "  2   2 0   0 1  ",
    ],
)
def test_documented_forms_give_node_indexed_evidence(text: str) -> None:
    found = evidence.loads(text, NETWORK)
    assert found.hard == {NETWORK.index("0"): 1, NETWORK.index("2"): 0}
    assert observed_by_uai_id(found) == {"0": 1, "2": 0}


def test_no_observations_in_either_form() -> None:
    assert evidence.loads("0", NETWORK).hard == {}
    assert evidence.loads("1 0", NETWORK).hard == {}


@pytest.mark.parametrize(
    ("text", "line", "column", "words"),
    [
        ("", 1, None, "file ends early: expected the number of observed variables"),
        ("3 0 1 2 0", 1, 1, "announces 3 observations but holds only 2"),
        ("1 0 1\n2 0", 2, 1, "unexpected '2' after the 1 observations"),
        ("1 3 1", 1, 3, "names variable 3, but the network's variables are 0..2"),
        ("1 -1 1", 1, 3, "must be at least 0"),
        ("1 1 2", 1, 5, "variable 1 is binary: value 2 is not 0 or 1"),
        ("2 1 1\n 1 0", 2, 2, "variable 1 is observed twice"),
        ("1 x 1", 1, 3, "found 'x'"),
        ("1 1 1.0", 1, 5, "found '1.0'"),
        ("2 0 1 2", 1, None, "file ends early: expected the value of variable 2"),
        ("1 1 0 1 1 0", 1, 9, "unexpected '1'"),  # older form: junk after its one sample
    ],
)
def test_malformed_files_name_the_position(
    text: str, line: int, column: int | None, words: str
) -> None:
    with pytest.raises(EvidenceFormatError) as caught:
        evidence.loads(text, NETWORK, source="q.evid")
    error = caught.value
    assert (error.source, error.line, error.column) == ("q.evid", line, column), str(error)
    assert words in error.message, str(error)


def test_read_from_file_and_dumps_round_trip(tmp_path: Path) -> None:
    original = Evidence(hard={NETWORK.index("1"): 1, NETWORK.index("0"): 0})
    text = evidence.dumps(original, NETWORK)
    assert text == "2 0 0 1 1\n"
    path = tmp_path / "net.uai.evid"
    path.write_text(text)
    assert evidence.read(path, NETWORK).hard == original.hard


def test_networks_not_read_from_uai_are_numbered_by_node_index() -> None:
    network = CredalNetwork()
    network.add_cpt("door", [], [0.1], [0.2])
    network.add_cpt("room", [0], [0.3, 0.4], [0.5, 0.6])
    found = evidence.loads("1 1 0", network)
    assert found.hard == {network.index("room"): 0}
    assert evidence.dumps(found, network) == "1 1 0\n"


def test_soft_evidence_is_refused_by_the_writer() -> None:
    with pytest.raises(ValueError, match="soft evidence"):
        evidence.dumps(Evidence(soft={0: (1.0, 2.0)}), NETWORK)

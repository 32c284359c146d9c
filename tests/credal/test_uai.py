"""UAI INTERVAL reader/writer: hand-worked files, the public benchmarks, round trips."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np
import pytest

from credal.network import CredalNetwork, Kind, Parent
from credal.readwrite import UAIFormatError, UnsupportedNetworkError, uai
from tests.support import ROOT

SHARED = Path(os.environ.get("CREDALMAP_SHARED", ROOT.parent / "shared"))
BENCHMARKS = SHARED / "credal-benchmarks" / "uai"

VALID = [
    "alarm", "cpcs54", "hailfinder", "largefam", "link", "mastermind1", "mastermind2",
    "mastermind3", "mildew", "munin", "pedigree1", "pedigree7", "pedigree9", "win95pts",
    "xandes", "xdiabetes", "zbarley", "zpigs", "zwater",
]  # fmt: skip

# (file, line of the first defect, words the message must contain), found by reading them.
INVALID = [
    ("child", 15, "variable 10 has two CPTs: factor 7 (line 12) and factor 10"),
    ("cpcs179", 3, "variable 1 has cardinality 4"),
    ("cpcs360", 3, "variable 76 has cardinality 0"),
    ("hepar2", 16, "variable 6 has two CPTs: factor 6 (line 11) and factor 11"),
    ("insurance", 19, "variable 14 has two CPTs: factor 6 (line 11) and factor 14"),
    ("pathfinder", 113, "variable 103 has two CPTs: factor 103 (line 108) and factor 108"),
]

needs_benchmarks = pytest.mark.skipif(
    not BENCHMARKS.is_dir(), reason=f"benchmark files not found at {BENCHMARKS}"
)

# Child 0 has parents 2 and 1 (scope order), so its rows are given (2, 1) = 00, 01, 10, 11.
# Variable 1 is a root, variable 2 has parent 1. Deliberately not in topological order.
SMALL = """INTERVAL
3
2 2 2
3
3 2 1 0
1 1
2 1 2

8
0.9 0.95  0.05 0.1
0.7 0.8   0.2 0.3
0.4 0.6   0.4 0.6
0.0 0.25  0.75 1.0
2
0.3 0.5   0.5 0.7
4
0.8 0.9   0.1 0.2
0.35 0.45 0.55 0.65
"""


def test_small_file_maps_rows_to_parents_in_scope_order() -> None:
    network = uai.loads(SMALL)
    assert network.names() == ["1", "2", "0"]  # parents first, UAI ids as names
    child = network.nodes[network.index("0")]
    assert [network.nodes[p].name for p in child.parent_indices] == ["2", "1"]
    np.testing.assert_allclose(child.lower, [0.05, 0.2, 0.4, 0.75])
    np.testing.assert_allclose(child.upper, [0.1, 0.3, 0.6, 1.0])
    root = network.nodes[network.index("1")]
    np.testing.assert_allclose([root.lower[0], root.upper[0]], [0.5, 0.7])
    middle = network.nodes[network.index("2")]
    np.testing.assert_allclose(middle.lower, [0.1, 0.55])
    np.testing.assert_allclose(middle.upper, [0.2, 0.65])


def _replace(old: str, new: str) -> str:
    assert SMALL.count(old) == 1
    return SMALL.replace(old, new)


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        (_replace("INTERVAL", "BAYES"), 1, "expected the header INTERVAL"),
        (_replace("2 2 2", "2 3 2"), 3, "variable 1 has cardinality 3"),
        (_replace("1 1\n", "1 0\n"), 6, "variable 0 has two CPTs: factor 0 (line 5) and factor 1"),
        (_replace("2 1 2\n", "2 1 1\n"), 7, "factor 2 lists variable 1 twice"),
        (_replace("2 1 2\n", "2 1 7\n"), 7, "names variable 7, but the variables are 0..2"),
        (_replace("1 1\n", "2 0 1\n"), 5, "through variables 0 -> 1 -> 2 -> 0"),
        (_replace("1.0\n2\n", "1.0\n4\n"), 14, "factor 1 (the CPT of variable 1) has 4 entries"),
        (_replace("0.7 0.8", "0.85 0.9"), 11, "row given 2=0, 1=1: P(X=0) in [0.85, 0.9]"),
        (_replace("0.35 0.45", "0.25 0.3"), 18, "row given 1=1: P(X=0) in [0.25, 0.3] and"),
        (_replace("0.0 0.25", "-0.1 0.25"), 13, "[-0.1, 0.25] for P(X=0) is not within"),
        (_replace("0.4 0.6   0.4", "0.6 0.4   0.4"), 12, "[0.6, 0.4] for P(X=0) is not within"),
        (_replace("0.3 0.5", "0.3 abc"), 15, "found 'abc'"),
        (_replace("0.3 0.5", "0.3 nan"), 15, "a finite number"),
        (SMALL.rstrip()[: SMALL.rstrip().rfind("\n")], 17, "file ends early: expected"),
        (SMALL + "0.5\n", 19, "unexpected '0.5' after the last factor table"),
        ("INTERVAL\n3\n2 2 2\n2\n1 0\n1 1\n", 4, "variable 2 has no CPT"),
    ],
)
def test_malformed_small_files_name_line_and_culprit(text: str, line: int, words: str) -> None:
    with pytest.raises(UAIFormatError) as caught:
        uai.loads(text, source="small.uai")
    error = caught.value
    assert (error.source, error.line) == ("small.uai", line), str(error)
    assert words in error.message, str(error)
    assert str(error).startswith(f"small.uai:{line}")


def test_rows_that_do_not_complement_but_meet_are_tightened_with_a_warning() -> None:
    # Variable 2's row given 1=1: P(X=0) in [0.35, 0.4] and P(X=1) in [0.55, 0.65] leave
    # P(X=1) in [0.6, 0.65]; the child's row given 2=0, 1=1: P(X=0) in [0.7, 0.85] and
    # P(X=1) in [0.2, 0.3] leave P(X=1) in [0.2, 0.3].
    text = SMALL.replace("0.35 0.45", "0.35 0.4").replace("0.7 0.8", "0.7 0.85")
    with pytest.warns(uai.UAIFormatWarning) as caught:
        network = uai.loads(text, source="small.uai")
    messages = sorted(str(w.message) for w in caught)
    assert len(messages) == 2
    assert messages[0].startswith("small.uai:11: factor 0 (the CPT of variable 0), row given 2=0")
    assert messages[0].endswith("P(X=1) in [0.2, 0.3]")
    assert messages[1].startswith("small.uai:18: factor 2 (the CPT of variable 2), row given 1=1")
    assert messages[1].endswith("P(X=1) in [0.6, 0.65]")
    middle = network.nodes[network.index("2")]
    np.testing.assert_allclose(middle.lower, [0.1, 0.6])
    np.testing.assert_allclose(middle.upper, [0.2, 0.65])
    child = network.nodes[network.index("0")]
    np.testing.assert_allclose(child.lower, [0.05, 0.2, 0.4, 0.75])
    np.testing.assert_allclose(child.upper, [0.1, 0.3, 0.6, 1.0])


def test_a_refused_file_warns_of_nothing() -> None:
    text = SMALL.replace("0.35 0.45", "0.35 0.4") + "0.5\n"  # a tightened row, then junk
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(UAIFormatError, match="unexpected '0.5'"):
            uai.loads(text)


# Variable 0's CPT given parents 2, 1 (scope 2 1 0), with its table written in the order
# of ascending ids (0, 1, 2: the child slowest, then 1, then 2): read in scope order no
# row complements, read in ascending order every row does.
ASCENDING = """INTERVAL
3
2 2 2
3
3 2 1 0
1 1
2 1 2
8
0.9 0.95  0.4 0.6  0.7 0.8  0.0 0.25
0.05 0.1  0.4 0.6  0.2 0.3  0.75 1.0
2
0.3 0.5   0.5 0.7
4
0.8 0.9   0.1 0.2
0.35 0.45 0.55 0.65
"""


def test_a_table_in_ascending_variable_order_is_read_so_with_a_warning() -> None:
    with pytest.warns(uai.UAIFormatWarning) as caught:
        network = uai.loads(ASCENDING, source="sorted.uai")
    assert [str(w.message) for w in caught] == [
        "sorted.uai:8: factor 0 (the CPT of variable 0): the table does not fit its scope "
        "order [2, 1, 0] but fits the ascending order of the variable ids [0, 1, 2] in every "
        "row, so it is read in that order"
    ]
    expected = uai.loads(SMALL)  # the same CPT, written in scope order
    for name in ("0", "1", "2"):
        got, want = network.nodes[network.index(name)], expected.nodes[expected.index(name)]
        np.testing.assert_array_equal(got.lower, want.lower)
        np.testing.assert_array_equal(got.upper, want.upper)


@needs_benchmarks
def test_cpcs54_is_read_with_its_five_ascending_tables_named() -> None:
    with pytest.warns(uai.UAIFormatWarning) as caught:
        network = uai.read(BENCHMARKS / "cpcs54.uai")
    assert len(network) == 54
    named = [w.message.message.split(":")[0] for w in caught]
    assert named == [f"factor {f} (the CPT of variable {f})" for f in (7, 10, 12, 13, 16)]
    assert all("ascending order" in str(w.message) for w in caught)


def test_cycle_through_three_variables_is_reported_as_arcs() -> None:
    text = (
        "INTERVAL\n3\n2 2 2\n3\n2 2 0\n2 0 1\n2 1 2\n" + "\n4\n0.5 0.5 0.5 0.5 0.5 0.5 0.5 0.5" * 3
    )
    with pytest.raises(UAIFormatError, match=r"cycle through variables 0 -> 1 -> 2 -> 0"):
        uai.loads(text)


@needs_benchmarks
@pytest.mark.filterwarnings("ignore::credal.readwrite.uai.UAIFormatWarning")  # cpcs54's tables
@pytest.mark.parametrize("name", VALID)
@pytest.mark.slow
def test_every_valid_benchmark_reads_with_its_declared_structure(name: str) -> None:
    path = BENCHMARKS / f"{name}.uai"
    network = uai.read(path)
    tokens = path.read_text().split()
    count = int(tokens[1])
    assert sorted(network.names(), key=int) == [str(i) for i in range(count)]
    # The preamble, read by hand: factor scopes, each child last.
    position, scopes = 3 + count, {}
    for _ in range(int(tokens[2 + count])):
        size = int(tokens[position])
        scope = tokens[position + 1 : position + 1 + size]
        scopes[scope[-1]] = scope[:-1]
        position += 1 + size
    for node in network.nodes:
        assert [network.nodes[p].name for p in node.parent_indices] == scopes[node.name]


@needs_benchmarks
@pytest.mark.parametrize(("name", "line", "words"), INVALID)
@pytest.mark.slow
def test_every_invalid_benchmark_gets_its_specific_error(name: str, line: int, words: str) -> None:
    path = BENCHMARKS / f"{name}.uai"
    with pytest.raises(UAIFormatError) as caught:
        uai.read(path)
    assert caught.value.line == line, str(caught.value)
    assert words in caught.value.message, str(caught.value)
    assert caught.value.source == str(path)


@needs_benchmarks
def test_the_benchmark_folder_holds_exactly_the_classified_files() -> None:
    found = sorted(p.stem for p in BENCHMARKS.glob("*.uai"))
    assert found == sorted(VALID + [name for name, _, _ in INVALID])


def assert_same_network(read_back: CredalNetwork, original: CredalNetwork, ids: list[int]) -> None:
    """``read_back`` (named by UAI id) equals ``original`` whose node i was written as ids[i]."""
    assert len(read_back) == len(original)
    for index, node in enumerate(original.nodes):
        copy = read_back.nodes[read_back.index(str(ids[index]))]
        assert copy.kind is Kind.CPT
        assert [int(read_back.nodes[p].name) for p in copy.parent_indices] == [
            ids[p] for p in node.parent_indices
        ]
        if node.kind is Kind.CPT:
            np.testing.assert_array_equal(copy.lower, node.lower)
            np.testing.assert_array_equal(copy.upper, node.upper)


@needs_benchmarks
def test_benchmark_round_trip_is_exact(tmp_path: Path) -> None:
    original = uai.read(BENCHMARKS / "alarm.uai")
    target = tmp_path / "alarm.uai"
    uai.write(original, target)
    assert_same_network(uai.read(target), original, [int(n) for n in original.names()])


def random_network(rng: np.random.Generator, size: int) -> CredalNetwork:
    """CPTs with random intervals plus AND/OR/NOT gates, arbitrary names."""
    network = CredalNetwork()
    for index in range(size):
        parents = sorted(rng.choice(index, size=min(index, rng.integers(0, 4)), replace=False))
        kind = rng.choice(["cpt", "and", "or", "not"]) if parents else "cpt"
        if kind == "not":
            network.add_gate(f"n{index}", Kind.NOT, parents[:1])
        elif kind in ("and", "or"):
            network.add_gate(f"n{index}", Kind(kind), parents)
        else:
            a, b = rng.random((2, 2 ** len(parents)))
            network.add_cpt(f"n{index}", parents, np.minimum(a, b), np.maximum(a, b))
    return network


def test_random_networks_round_trip_with_gates_as_deterministic_rows() -> None:
    rng = np.random.default_rng(7)
    for _ in range(20):
        original = random_network(rng, 8)
        read_back = uai.loads(uai.dumps(original))
        assert_same_network(read_back, original, list(range(len(original))))
        for index, node in enumerate(original.nodes):
            if node.kind is Kind.CPT:
                continue
            copy = read_back.nodes[read_back.index(str(index))]
            np.testing.assert_array_equal(copy.lower, copy.upper)
            for row, value in enumerate(copy.lower):
                bits = [(row >> (len(node.parents) - 1 - k)) & 1 for k in range(len(node.parents))]
                expected = {Kind.AND: all(bits), Kind.OR: any(bits), Kind.NOT: not bits[0]}
                assert value == float(expected[node.kind])


def test_lifted_network_is_refused_and_the_target_file_is_untouched(tmp_path: Path) -> None:
    network = CredalNetwork()
    network.add_cpt("a", [], [0.2], [0.3])
    network.add_gate("some_a", Kind.OR, [Parent(0, multiplicity=5)])
    target = tmp_path / "net.uai"
    target.write_text("previous contents")
    with pytest.raises(UnsupportedNetworkError, match="expand before writing"):
        uai.write(network, target)
    assert target.read_text() == "previous contents"
    assert [p.name for p in tmp_path.iterdir()] == ["net.uai"]


def test_gate_with_too_many_parents_is_refused() -> None:
    network = CredalNetwork()
    for index in range(13):
        network.add_cpt(f"x{index}", [], [0.5], [0.5])
    network.add_gate("all", Kind.AND, list(range(13)))
    with pytest.raises(UnsupportedNetworkError, match="'all': a AND gate with 13 parents"):
        uai.dumps(network)


@needs_benchmarks
@pytest.mark.filterwarnings("ignore::credal.readwrite.uai.UAIFormatWarning")  # cpcs54's tables
@pytest.mark.parametrize("name", VALID)
@pytest.mark.slow
def test_l2u_converges_on_every_valid_benchmark_with_evidence(name: str) -> None:
    from benchmarks.bench_uai import sampled_evidence
    from credal.inference import L2U

    network = uai.read(BENCHMARKS / f"{name}.uai")
    evidence = sampled_evidence(network, np.random.default_rng(1))
    result = L2U(network, max_sweeps=200).query(evidence)
    assert result.converged and result.sweeps < 200
    assert np.all((result.lower >= 0) & (result.lower <= result.upper + 1e-12))
    assert np.all(result.upper <= 1)
    for node, value in evidence.hard.items():
        assert result[node] == (value, value)

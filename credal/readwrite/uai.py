"""UAI ``INTERVAL`` files: binary credal networks with interval CPTs.

The reader checks every rule of the format (binary variables, one CPT per variable with
the child last, complementing P(X=0 | u) and P(X=1 | u) intervals) and refuses a file that
breaks one with the line and the factor or variable at fault; a table written in ascending
variable order, and a row whose intervals meet without complementing, are read (tightened
to the credal set they define) with a ``UAIFormatWarning``. Nodes are named by their UAI
index. The layout and the rules: docs/design.md §3.11.
"""

from __future__ import annotations

import heapq
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from credal.network import CredalNetwork, FloatArray
from credal.readwrite.errors import UAIFormatError
from credal.readwrite.rows import interval_rows, parent_states, require_unlifted
from credal.readwrite.tokens import Token, TokenStream
from ontology.files import replace_atomically

HEADER = "INTERVAL"
COMPLEMENT_TOLERANCE = 1e-6
"""How far P(X=0) and P(X=1) bounds may miss complementing: printed decimals round."""


class UAIFormatWarning(UserWarning):
    """A UAI INTERVAL file read with a repair: ``source:line: message`` says where and how."""

    def __init__(self, source: str, line: int, message: str) -> None:
        self.source = source
        self.line = line
        self.message = message
        super().__init__(f"{source}:{line}: {message}")


@dataclass(frozen=True)
class _Factor:
    """One CPT as declared in the preamble: its position in the file and its scope."""

    number: int
    child: int
    parents: tuple[int, ...]
    line: int

    def describe(self) -> str:
        return f"factor {self.number} (the CPT of variable {self.child})"


def read(path: str | os.PathLike[str]) -> CredalNetwork:
    """Read a UAI INTERVAL file; raises UAIFormatError naming line and factor/variable."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as error:
        raise UAIFormatError(str(path), 1, "not a text file (invalid UTF-8)") from error
    network, repairs = _parse(text, str(path))
    _warn(repairs)
    return network


def loads(text: str, source: str = "<string>") -> CredalNetwork:
    """Parse the text of a UAI INTERVAL file; ``source`` names it in error messages."""
    network, repairs = _parse(text, source)
    _warn(repairs)
    return network


def _warn(repairs: list[UAIFormatWarning]) -> None:
    """Each repair as a warning attributed to the caller of ``read`` or ``loads``, once the
    whole file has been read (a file that is refused warns of nothing)."""
    for repair in repairs:
        warnings.warn(repair, stacklevel=3)


def _parse(text: str, source: str) -> tuple[CredalNetwork, list[UAIFormatWarning]]:
    stream = TokenStream(text, source, UAIFormatError)
    _read_header(stream)
    count, _ = stream.integer("the number of variables", minimum=1)
    _read_cardinalities(stream, count)
    factors = _read_scopes(stream, count)
    order = _topological_order(stream, factors)
    repairs: list[UAIFormatWarning] = []
    tables = {factor.child: _read_table(stream, factor, repairs) for factor in factors}
    stream.expect_end("the last factor table")

    by_child = {factor.child: factor for factor in factors}
    network = CredalNetwork()
    for variable in order:
        lower, upper = tables[variable]
        parents = [network.index(str(p)) for p in by_child[variable].parents]
        network.add_cpt(str(variable), parents, lower, upper)
    return network, repairs


def _read_header(stream: TokenStream) -> None:
    token = stream.take(f"the header {HEADER}")
    if token.text != HEADER:
        raise stream.error(
            token,
            f"expected the header {HEADER} (a credal network), found {token.text!r}",
        )


def _read_cardinalities(stream: TokenStream, count: int) -> None:
    for variable in range(count):
        cardinality, token = stream.integer(f"the cardinality of variable {variable}")
        if cardinality != 2:
            raise stream.error(
                token,
                f"variable {variable} has cardinality {cardinality}; "
                "only binary variables (cardinality 2) are supported",
            )


def _read_scopes(stream: TokenStream, count: int) -> list[_Factor]:
    factor_count, count_token = stream.integer("the number of factors")
    factors: list[_Factor] = []
    owner: dict[int, _Factor] = {}
    for number in range(factor_count):
        size, size_token = stream.integer(f"the scope size of factor {number}", minimum=1)
        scope: list[int] = []
        for position in range(size):
            variable, token = stream.integer(f"variable {position} in the scope of factor {number}")
            if variable >= count:
                raise stream.error(
                    token,
                    f"factor {number} names variable {variable}, "
                    f"but the variables are 0..{count - 1}",
                )
            if variable in scope:
                raise stream.error(token, f"factor {number} lists variable {variable} twice")
            scope.append(variable)
        factor = _Factor(number, scope[-1], tuple(scope[:-1]), size_token.line)
        if factor.child in owner:
            first = owner[factor.child]
            raise stream.error(
                size_token,
                f"variable {factor.child} has two CPTs: factor {first.number} "
                f"(line {first.line}) and factor {number} both list it last",
            )
        owner[factor.child] = factor
        factors.append(factor)
    missing = [v for v in range(count) if v not in owner]
    if missing:
        shown = ", ".join(map(str, missing[:10])) + (", ..." if len(missing) > 10 else "")
        raise stream.error(
            count_token,
            f"variable {missing[0]} has no CPT (no factor lists it last); "
            f"variables without a CPT: {shown}",
        )
    return factors


def _topological_order(stream: TokenStream, factors: list[_Factor]) -> list[int]:
    """Variables parents-first, smallest index first among the ready ones (deterministic)."""
    waiting = {f.child: len(f.parents) for f in factors}
    children: dict[int, list[int]] = {f.child: [] for f in factors}
    for factor in factors:
        for parent in factor.parents:
            children[parent].append(factor.child)
    ready = [v for v, n in waiting.items() if n == 0]
    heapq.heapify(ready)
    order: list[int] = []
    while ready:
        variable = heapq.heappop(ready)
        order.append(variable)
        for child in children[variable]:
            waiting[child] -= 1
            if waiting[child] == 0:
                heapq.heappush(ready, child)
    if len(order) < len(factors):
        by_child = {f.child: f for f in factors}
        cycle = _find_cycle(by_child, {v for v, n in waiting.items() if n > 0})
        factor = by_child[cycle[-1]]
        arcs = " -> ".join(map(str, cycle))
        raise UAIFormatError(
            stream.source,
            factor.line,
            f"the CPTs form a directed cycle through variables {arcs} "
            f"(each arrow is parent -> child), starting at {factor.describe()}",
        )
    return order


def _find_cycle(by_child: dict[int, _Factor], stuck: set[int]) -> list[int]:
    """A cycle among variables left over by Kahn's algorithm, as parent -> ... -> child."""
    path: list[int] = []
    seen: dict[int, int] = {}
    variable = min(stuck)
    while variable not in seen:
        seen[variable] = len(path)
        path.append(variable)
        variable = next(p for p in by_child[variable].parents if p in stuck)
    # ``path`` walks child -> parent; the cycle is its tail from the repeated variable.
    cycle = path[seen[variable] :] + [variable]
    return cycle[::-1]


def _read_table(
    stream: TokenStream, factor: _Factor, repairs: list[UAIFormatWarning]
) -> tuple[np.ndarray, np.ndarray]:
    """The factor's rows as bounds of P(child=1 | parents), checked row by row; a table
    read in ascending order or a row tightened is appended to ``repairs``."""
    expected = 2 ** (len(factor.parents) + 1)
    entries, count_token = stream.integer(f"the entry count of {factor.describe()}")
    if entries != expected:
        raise stream.error(
            count_token,
            f"{factor.describe()} has {entries} entries; its scope of "
            f"{len(factor.parents) + 1} binary variables needs {expected}",
        )
    values = np.empty((expected, 2))
    tokens: list[Token] = []
    for entry in range(expected):
        what = f"entry {entry} of {factor.describe()}"
        values[entry, 0], first = stream.number(f"the lower bound of {what}")
        values[entry, 1], _ = stream.number(f"the upper bound of {what}")
        tokens.append(first)
    states = parent_states(len(factor.parents))
    for entry, (lo, hi) in enumerate(values):
        if not 0.0 <= lo <= hi <= 1.0:
            row, state = divmod(entry, 2)
            raise stream.error(
                tokens[entry],
                f"{factor.describe()}, {_describe_row(factor, states[row])}: interval "
                f"[{lo}, {hi}] for P(X={state}) is not within 0 <= lower <= upper <= 1",
            )
    pairs = values.reshape(-1, 2, 2)  # [row u, child state x, (lower, upper)]
    if not _complements(pairs).all():
        ascending = values[_ascending_layout(factor)].reshape(-1, 2, 2)
        if _complements(ascending).all():
            repairs.append(
                UAIFormatWarning(
                    stream.source,
                    count_token.line,
                    f"{factor.describe()}: the table does not fit its scope order "
                    f"{_scope(factor)} but fits the ascending order of the variable ids "
                    f"{sorted(_scope(factor))} in every row, so it is read in that order",
                )
            )
            pairs = ascending
    return _tightened(stream, factor, pairs, tokens, repairs)


def _tightened(
    stream: TokenStream,
    factor: _Factor,
    pairs: np.ndarray,
    tokens: list[Token],
    repairs: list[UAIFormatWarning],
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of P(X=1) per row; a row whose intervals do not complement is tightened to
    the credal set they define (a repair), or refused when they have no point in common."""
    states = parent_states(len(factor.parents))
    lower, upper = pairs[:, 1, 0].copy(), pairs[:, 1, 1].copy()
    for row in np.flatnonzero(~_complements(pairs)):
        (lo0, hi0), (lo1, hi1) = pairs[row]
        where = f"{factor.describe()}, {_describe_row(factor, states[row])}"
        given = f"P(X=0) in [{lo0}, {hi0}] and P(X=1) in [{lo1}, {hi1}]"
        low, high = max(lo1, 1.0 - hi0), min(hi1, 1.0 - lo0)
        if low > high + COMPLEMENT_TOLERANCE:
            raise stream.error(
                tokens[2 * row],
                f"{where}: {given} have no probability in common (P(X=1) would need to lie "
                f"in [{lo1}, {hi1}] and in [{1.0 - hi0:.6g}, {1.0 - lo0:.6g}]): the row "
                "defines no distribution",
            )
        if low > high:  # they meet within the rounding tolerance: at one point
            low = high = (low + high) / 2
        lower[row], upper[row] = low, high
        repairs.append(
            UAIFormatWarning(
                stream.source,
                tokens[2 * row].line,
                f"{where}: {given} do not complement; the row is read as the credal set "
                f"they define, P(X=1) in [{lower[row]:.6g}, {upper[row]:.6g}]",
            )
        )
    return lower, upper


def _complements(pairs: FloatArray) -> np.ndarray:
    """Per row of (row, state, bound) pairs: whether P(X=0) and P(X=1) complement."""
    lo0, hi0, lo1, hi1 = pairs[:, 0, 0], pairs[:, 0, 1], pairs[:, 1, 0], pairs[:, 1, 1]
    return (np.abs(lo0 - (1.0 - hi1)) <= COMPLEMENT_TOLERANCE) & (
        np.abs(hi0 - (1.0 - lo1)) <= COMPLEMENT_TOLERANCE
    )


def _scope(factor: _Factor) -> list[int]:
    return [*factor.parents, factor.child]


def _ascending_layout(factor: _Factor) -> np.ndarray:
    """For each entry in scope order, its position in a table laid out over the scope's
    variables in ascending id order (the last fastest)."""
    scope = _scope(factor)
    bits = parent_states(len(scope))  # scope order, the last variable fastest
    place = {variable: rank for rank, variable in enumerate(sorted(scope))}
    weights = np.array([1 << (len(scope) - 1 - place[v]) for v in scope], dtype=np.int64)
    return bits @ weights


def _describe_row(factor: _Factor, state: np.ndarray) -> str:
    if not factor.parents:
        return "its only row"
    given = ", ".join(f"{p}={int(s)}" for p, s in zip(factor.parents, state, strict=True))
    return f"row given {given}"


def dumps(network: CredalNetwork) -> str:
    """The network as UAI INTERVAL text; gates become deterministic 0/1 CPTs.

    Variables are numbered by node name when the names are exactly "0".."n-1" (a
    network read from UAI keeps its numbering), otherwise by node index; the format
    has no names. Raises UnsupportedNetworkError for lifted networks and huge gates.
    """
    require_unlifted(network)
    ids = variable_ids(network)
    count = len(network)
    scopes: list[str] = []
    tables: list[str] = []
    for index in sorted(range(count), key=ids.__getitem__):
        node = network.nodes[index]
        scope = [ids[p] for p in node.parent_indices] + [ids[index]]
        scopes.append(" ".join(map(str, [len(scope), *scope])))
        lower, upper = interval_rows(node)
        tables.append(f"\n{2 * lower.size}")
        for lo, hi in zip(lower.tolist(), upper.tolist(), strict=True):
            # P(X=1) exactly (repr round-trips); P(X=0) is only checked against it.
            tables.append(f"{1.0 - hi:.15g} {1.0 - lo:.15g}\n{lo!r} {hi!r}")
    header = [HEADER, str(count), " ".join(["2"] * count), str(count)]
    return "\n".join(header + scopes + tables) + "\n"


def variable_ids(network: CredalNetwork) -> list[int]:
    """The UAI variable id of each node: its name if the names are exactly "0".."n-1"
    (a network read from UAI keeps its numbering), otherwise its node index."""
    names = network.names()
    if sorted(names) == sorted(str(i) for i in range(len(names))):
        return [int(name) for name in names]
    return list(range(len(names)))


def write(network: CredalNetwork, path: str | os.PathLike[str]) -> None:
    """Write ``dumps(network)`` to ``path`` atomically: readers never see half a file."""
    replace_atomically(path, dumps(network))

"""UAI evidence files: hard observations of variables, numbered as in the UAI network file.

Variables are numbered as ``credal.readwrite.uai`` numbers them: for a network read
from a UAI file, by the file's own ids.

The current form (UAI competitions since 2014) is one sample: ``N var value var value ...``.
The older multi-sample form (still read by CREMA, for one) puts a sample count first:
``1  N var value ...``. Line breaks carry no meaning. A one-sample file of the older form
starts with 1 and has an even number of tokens (2 + 2N), the current form an odd number
(1 + 2N), so the two are told apart without guessing. A query takes one evidence set,
so only one-sample files are read.
"""

from __future__ import annotations

import os
from pathlib import Path

from credal.network import CredalNetwork, Evidence
from credal.readwrite.errors import EvidenceFormatError, UnsupportedNetworkError
from credal.readwrite.tokens import TokenStream
from credal.readwrite.uai import variable_ids


def read(path: str | os.PathLike[str], network: CredalNetwork) -> Evidence:
    """Read an evidence file for ``network``; raises EvidenceFormatError with the position."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as error:
        raise EvidenceFormatError(str(path), 1, "not a text file (invalid UTF-8)") from error
    return loads(text, network, source=str(path))


def loads(text: str, network: CredalNetwork, source: str = "<string>") -> Evidence:
    """Parse evidence text into ``Evidence`` keyed by node index of ``network``."""
    stream = TokenStream(text, source, EvidenceFormatError)
    node_of = {variable: node for node, variable in enumerate(variable_ids(network))}
    if len(stream.tokens) % 2 == 0 and stream.tokens and stream.tokens[0].text == "1":
        stream.take("the number of evidence samples")
    observed, count_token = stream.integer("the number of observed variables")
    hard: dict[int | str, int] = {}
    for number in range(observed):
        if stream.peek() is None:
            raise stream.error(
                count_token,
                f"the file announces {observed} observations but holds only {number}",
            )
        variable, token = stream.integer(f"the variable of observation {number}")
        if variable not in node_of:
            raise stream.error(
                token,
                f"observation {number} names variable {variable}, "
                f"but the network's variables are 0..{len(network) - 1}",
            )
        node = node_of[variable]
        if node in hard:
            raise stream.error(token, f"variable {variable} is observed twice")
        value, token = stream.integer(f"the value of variable {variable}")
        if value not in (0, 1):
            raise stream.error(token, f"variable {variable} is binary: value {value} is not 0 or 1")
        hard[node] = value
    stream.expect_end(f"the {observed} observations the file announces")
    return Evidence(hard=hard)


def dumps(evidence: Evidence, network: CredalNetwork) -> str:
    """Hard evidence as a one-sample UAI evidence line, numbered as ``uai.dumps`` numbers.

    Soft evidence has no UAI form, so it is refused rather than dropped silently.
    """
    resolved = evidence.resolved(network)
    if resolved.soft:
        raise UnsupportedNetworkError("soft evidence cannot be written in the UAI evidence "
                                      "format")
    ids = variable_ids(network)
    pairs = sorted((ids[node], value) for node, value in resolved.hard.items())
    return " ".join(map(str, [len(pairs), *(x for pair in pairs for x in pair)])) + "\n"

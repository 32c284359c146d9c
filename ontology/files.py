"""Files, shared by every layer: atomic file replacement, used by every writer.

It lives in the bottom layer (every package already depends on ``ontology``) so that
ontology files, OWL exports, UAI networks, the service's ontology copy and the SIFT
feature cache are all written the same way: readers (a person's editor, a second
process, a file watcher) see the old file or the new one, never half of one.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def replace_atomically(target: str | os.PathLike[str], data: bytes | str) -> None:
    """Write ``data`` (text as UTF-8) to a temporary file beside ``target``, then rename it
    over ``target``; on any failure the temporary file is removed and ``target`` is left
    as it was."""
    target = Path(target)
    payload = data.encode("utf-8") if isinstance(data, str) else data
    descriptor, temporary = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.",
                                             suffix=".tmp")
    try:
        with os.fdopen(descriptor, "wb") as stream:
            stream.write(payload)
        os.replace(temporary, target)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise

"""Files, shared by every layer: atomic file replacement, used by every writer.

It lives in the bottom layer (every package already depends on ``ontology``) so that
ontology files, OWL exports, UAI networks, the service's ontology copy and the SIFT
feature cache are all written the same way: readers (a person's editor, a second
process, a file watcher) see the old file or the new one, never half of one.

The new file gets the mode a plain ``open(target, "w")`` would give it: the mode of the
file it replaces, or 0666 less the process's umask for a new file. (A temporary file from
``tempfile.mkstemp`` is 0600, which would make every written file private to its owner.)
"""

from __future__ import annotations

import os
import secrets
import stat
from pathlib import Path

#: Mode of a new file before the umask takes its bits away, as ``open()`` uses.
NEW_FILE_MODE = 0o666


def replace_atomically(target: str | os.PathLike[str], data: bytes | str) -> None:
    """Write ``data`` (text as UTF-8) to a temporary file beside ``target``, then rename it
    over ``target``; on any failure the temporary file is removed and ``target`` is left
    as it was."""
    target = Path(target)
    payload = data.encode("utf-8") if isinstance(data, str) else data
    descriptor, temporary = _create_temporary(target)
    try:
        with os.fdopen(descriptor, "wb") as stream:
            existing = _existing_mode(target)
            if existing is not None:
                os.fchmod(stream.fileno(), existing)
            stream.write(payload)
        os.replace(temporary, target)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def _create_temporary(target: Path) -> tuple[int, Path]:
    """A new, empty file beside ``target``, created with NEW_FILE_MODE so that the kernel
    applies the umask (reading the umask itself would change it for every thread)."""
    while True:
        temporary = target.parent / f".{target.name}.{secrets.token_hex(6)}.tmp"
        try:
            flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
            return os.open(temporary, flags, NEW_FILE_MODE), temporary
        except FileExistsError:
            continue


def _existing_mode(target: Path) -> int | None:
    """The permission bits of the regular file at ``target``, or None if there is none."""
    try:
        status = target.stat()
    except FileNotFoundError:
        return None
    return stat.S_IMODE(status.st_mode) if stat.S_ISREG(status.st_mode) else None

"""Files written whole or not at all.

What roadsim reads back later, a sweep's cases and table (``experiments.sweep``) and a
training run's held-out evaluations (``train.heldout``), must never be found half
written: a process stopped mid-write (a Ray worker cancelled, Ctrl-C, a full disk) would
leave a truncated JSON on which the next reader fails, and a rerun would take the case as
done. ``write_whole`` writes a temporary file beside the target and renames it over the
target (``os.replace``: atomic within one file system, POSIX rename(2)), so a reader
finds the old file or the new one. Libraries and experiments both use it (it imports
nothing of roadsim).
"""

from __future__ import annotations

import os
import pathlib


def write_whole(path, data: bytes) -> None:
    """Writes ``data`` to ``path`` whole or not at all: into ``.<name>.<pid>.tmp`` in the
    same folder (this process's own), renamed over ``path``; the temporary file removed
    again where the write failed (the error raised, ``path`` as it was)."""
    path = pathlib.Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)

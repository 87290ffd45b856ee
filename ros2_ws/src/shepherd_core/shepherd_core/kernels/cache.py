"""numba's on-disk cache of the kernels, kept in step with the sources it was compiled from.

numba keys a cached kernel on its own file's modification time and size only. A kernel that
calls one in another file (the physics step calls the target law, the selection the geometry)
keeps the callee's old machine code after that file alone changes: an edit, a ``git pull``.
:func:`keep_consistent` runs once per process when the kernels are imported, before any of
them is called (and so loaded from the cache): it compares the modification times and sizes of
every kernel file with a stamp written next to the cache, and on any difference removes the
cache entries of these files and writes the new stamp, so every kernel compiles from the current
sources on its first call. An unwritable cache is left alone (numba does not write there either).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

STAMP = "shepherd-sources.stamp"


def sources_stamp(folder: Path) -> str:
    """A digest of the name, modification time (ns) and size of every ``*.py`` file in ``folder``."""
    digest = hashlib.sha256()
    for path in sorted(folder.glob("*.py")):
        st = path.stat()
        digest.update(f"{path.name} {st.st_mtime_ns} {st.st_size}\n".encode())
    return digest.hexdigest()


def keep_consistent(folder: Path, cache_dir: str | None) -> bool:
    """Remove the numba cache entries in ``cache_dir`` of the modules in ``folder`` when any of
    their sources changed since the stamp there was written; returns whether entries were removed."""
    if not cache_dir:
        return False
    cache = Path(cache_dir)
    stamp_file = cache / STAMP
    try:
        stamp = sources_stamp(folder)
        if stamp_file.is_file() and stamp_file.read_text() == stamp:
            return False
        modules = {path.stem for path in folder.glob("*.py")}
        removed = False
        for entry in cache.glob("*.nb[ic]"):
            if entry.name.split(".", 1)[0] in modules:
                entry.unlink(missing_ok=True)
                removed = True
        partial = cache / f"{STAMP}.{os.getpid()}"
        partial.write_text(stamp)
        os.replace(partial, stamp_file)
        return removed
    except OSError:
        return False

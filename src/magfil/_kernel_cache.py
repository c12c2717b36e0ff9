"""Keep numba's on-disk kernel cache consistent with the kernels' sources.

numba caches each ``cache=True`` function next to its source (``__pycache__/*.nbi``,
``*.nbc``) and invalidates an entry when *that function's own file* changes; a kernel
compiled together with functions from other files (``kernels.seed_rhs`` calls into
``mobility``, ``native``'s callbacks into ``dense_lu`` and ``batched``) keeps their old
code when only those files change, and loads a module that has since been renamed as an
error. In an installed package all files change together on an upgrade, but in a working
tree (an editable install, ``git pull``, a branch switch) a stale entry would silently run
old physics. So at import, before any kernel is loaded, the sizes and modification times
of the files that hold kernels (:data:`KERNEL_FILES`) are compared with those recorded
when the cache was last made consistent; if any differs, every cached kernel of the
package is removed (they recompile on first use) and the new record is written. A
read-only installation is left as it is.
"""

from __future__ import annotations

import os

PACKAGE = os.path.dirname(os.path.abspath(__file__))
KERNEL_FILES = (  # every module with numba functions (tests/test_kernel_cache.py checks the list)
    "dense_lu.py",
    "integrate.py",
    "native.py",
    "model/banded.py",
    "model/batched.py",
    "model/drag.py",
    "model/fields.py",
    "model/kernels.py",
    "model/mobility.py",
    "model/sbt_kernels.py",
)
RECORD = os.path.join(PACKAGE, "__pycache__", "kernel-sources.txt")


def _stamp() -> str:
    lines = []
    for name in KERNEL_FILES:
        try:
            info = os.stat(os.path.join(PACKAGE, name))
        except OSError:
            lines.append(f"{name} missing")
            continue
        lines.append(f"{name} {info.st_size} {info.st_mtime_ns}")
    return "\n".join(lines) + "\n"


def cached_kernels() -> list[str]:
    """The numba cache files of the package (index and data files)."""
    found = []
    for folder, _, files in os.walk(PACKAGE):
        if os.path.basename(folder) == "__pycache__":
            found += [os.path.join(folder, f) for f in files if f.endswith((".nbi", ".nbc"))]
    return found


def ensure_consistent() -> bool:
    """Remove the package's cached kernels if a kernel source changed since they were made.

    Returns whether anything was removed. Never raises: a cache that cannot be read or
    written is numba's to handle.
    """
    stamp = _stamp()
    try:
        with open(RECORD) as f:
            if f.read() == stamp:
                return False
    except OSError:
        pass
    try:
        stale = cached_kernels()
        for path in stale:
            try:
                os.remove(path)
            except FileNotFoundError:  # another process removed it first
                pass
        os.makedirs(os.path.dirname(RECORD), exist_ok=True)
        partial = f"{RECORD}.{os.getpid()}.tmp"
        with open(partial, "w") as f:
            f.write(stamp)
        os.replace(partial, RECORD)
    except OSError:
        return False
    return bool(stale)

"""The kernel cache is made consistent with the kernels' sources (magfil._kernel_cache)."""

from __future__ import annotations

import re
from pathlib import Path

from magfil import _kernel_cache


def test_every_module_with_numba_functions_is_watched():
    package = Path(_kernel_cache.__file__).parent
    decorated = re.compile(r"^@(njit|cfunc|numba\.njit)\b", re.MULTILINE)
    found = {str(p.relative_to(package)) for p in package.rglob("*.py") if decorated.search(p.read_text())}
    assert found == set(_kernel_cache.KERNEL_FILES)


def test_a_changed_kernel_source_removes_every_cached_kernel(tmp_path, monkeypatch):
    (tmp_path / "model").mkdir()
    for name in ("a.py", "model/b.py"):
        (tmp_path / name).write_text("x = 1\n")
    caches = [
        tmp_path / "__pycache__" / "a.f-1.py311.nbi",
        tmp_path / "model" / "__pycache__" / "b.g-2.py311.1.nbc",
    ]
    monkeypatch.setattr(_kernel_cache, "PACKAGE", str(tmp_path))
    monkeypatch.setattr(_kernel_cache, "KERNEL_FILES", ("a.py", "model/b.py"))
    monkeypatch.setattr(_kernel_cache, "RECORD", str(tmp_path / "__pycache__" / "kernel-sources.txt"))

    def make_caches():
        for c in caches:
            c.parent.mkdir(exist_ok=True)
            c.write_bytes(b"compiled")

    assert not _kernel_cache.ensure_consistent()  # first use: records the sources
    make_caches()
    assert not _kernel_cache.ensure_consistent() and all(c.exists() for c in caches)  # nothing changed
    (tmp_path / "model" / "b.py").write_text("x = 2  # edited\n")  # another file than a.py's kernels
    assert _kernel_cache.ensure_consistent()
    assert not any(c.exists() for c in caches)
    make_caches()
    assert not _kernel_cache.ensure_consistent() and all(c.exists() for c in caches)  # recorded anew
    (tmp_path / "a.py").unlink()  # a kernel module removed or renamed
    assert _kernel_cache.ensure_consistent() and not any(c.exists() for c in caches)

"""The numba cache directory follows every kernel source, not only each function's own file."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numba

from foamshear._kernels import _cache as _numba_cache
from foamshear._kernels.forces import compute_forces
from foamshear._kernels.integrate import advance_gear5

PACKAGE = Path(_numba_cache.__file__).resolve().parents[1]


def test_every_file_with_numba_functions_is_hashed():
    defining = {
        p.relative_to(PACKAGE).as_posix()
        for p in PACKAGE.rglob("*.py")
        if re.search(r"^@njit", p.read_text(), flags=re.MULTILINE)
    }
    assert defining  # the scan found the kernels
    assert defining <= set(_numba_cache.NUMBA_SOURCES)
    assert all((PACKAGE / name).is_file() for name in _numba_cache.NUMBA_SOURCES)


def test_digest_changes_with_a_callee_in_another_file(tmp_path, monkeypatch):
    copy = tmp_path / "foamshear"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(_numba_cache, "_ROOT", copy)
    before = _numba_cache.sources_digest()
    assert before == _numba_cache.sources_digest()
    (copy / "paper" / "reproduce.py").write_text("# not numba code\n")
    assert _numba_cache.sources_digest() == before
    # the edit that a per-file time stamp misses: the pair law, compiled into the integrator
    law = copy / "_kernels" / "potentials.py"
    law.write_text(law.read_text() + "\nEXTRA_LAW = 1\n")
    after = _numba_cache.sources_digest()
    assert after != before
    assert _numba_cache.cache_dir(tmp_path).name == f"foamshear-{after}"


def test_kernels_cache_under_the_digest_directory():
    expected = _numba_cache.cache_dir()
    assert Path(numba.config.CACHE_DIR) == expected
    for kernel in (compute_forces, advance_gear5):
        assert Path(kernel._cache._cache_path).is_relative_to(expected)


def test_default_base_without_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    path = _numba_cache.cache_dir()
    assert path.name.startswith("foamshear-")
    in_tree = PACKAGE / "_kernels" / "__pycache__"
    checkout = PACKAGE.parent.parent / ".numba_cache"  # what the Makefile names
    assert path.parent in (checkout, in_tree, Path.home() / ".cache" / "foamshear")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert _numba_cache.cache_dir().parent == tmp_path


def test_kernels_cached_reads_numbas_index(tmp_path, monkeypatch):
    """The rule of `kernels_cached`, on numba's own index files: a kernel that ran is cached;
    in an empty cache nothing is (the command line's compile note)."""
    import foamshear._kernels._cache as cache
    from foamshear import make_packing, simulate_oscillatory
    from foamshear.engine.engine import kernels_cached

    simulate_oscillatory(make_packing(n_total=40, seed=3), omega=0.5, cycles=1,
                         transient_cycles=0, threads=1)  # fmt: skip
    assert kernels_cached(1, 40, "gear")  # its .nbi is in this build's cache now
    monkeypatch.setattr(cache, "cache_dir", lambda base=None: tmp_path)
    assert not kernels_cached(1, 40, "gear")
    (tmp_path / "_kernels_x").mkdir()
    (tmp_path / "_kernels_x" / "integrate.advance_gear5-170.py311.nbi").write_bytes(b"")
    assert kernels_cached(1, 40, "gear")
    assert not kernels_cached(1, 40, "verlet") and not kernels_cached(2, 40, "gear")

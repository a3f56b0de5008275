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
    """The rule of `kernels_cached`, on numba's own index files: the kernels of a run that ran
    are cached; in an empty cache nothing is, and a run is cached only when all of its
    kernels are, the integrator, the list build and the measuring ones (the command line's
    compile note)."""
    import foamshear._kernels._cache as cache
    from foamshear import make_packing, simulate_oscillatory
    from foamshear.engine.engine import kernels_cached

    simulate_oscillatory(make_packing(n_total=40, seed=3), omega=0.5, cycles=1,
                         transient_cycles=0, threads=1)  # fmt: skip
    assert kernels_cached(1, 40, "gear")  # their .nbi are in this build's cache now
    monkeypatch.setattr(cache, "cache_dir", lambda base=None: tmp_path)
    assert not kernels_cached(1, 40, "gear")
    (tmp_path / "_kernels_x").mkdir()
    names = ["integrate.advance_gear5", "neighbors.build_pairs", "forces.observe"]
    for name in names:
        (tmp_path / "_kernels_x" / f"{name}-170.py311.nbi").write_bytes(b"")
    assert not kernels_cached(1, 40, "gear")  # the profiles' kernel is not
    (tmp_path / "_kernels_x" / "sampling.sample-40.py311.nbi").write_bytes(b"")
    assert kernels_cached(1, 40, "gear")
    assert not kernels_cached(1, 40, "verlet") and not kernels_cached(2, 40, "gear")


def _njit_functions() -> dict[tuple[str, str], tuple[dict[str, str], set[tuple[str, str]]]]:
    """Every ``@njit`` function of the kernels: (module, name) → (decorator keywords as source
    text, the kernels it calls by name, resolved through the relative imports)."""
    import ast

    found = {}
    for path in sorted((PACKAGE / "_kernels").glob("*.py")):
        mod = path.stem
        tree = ast.parse(path.read_text())
        imported = {
            alias.asname or alias.name: (node.module, alias.name)
            for node in tree.body
            if isinstance(node, ast.ImportFrom) and node.level == 1
            for alias in node.names
        }
        for node in tree.body:
            if not isinstance(node, ast.FunctionDef):
                continue
            deco = [
                d
                for d in node.decorator_list
                if isinstance(d, ast.Call) and getattr(d.func, "id", "") == "njit"
            ]
            if not deco:
                continue
            keywords = {k.arg: ast.unparse(k.value) for k in deco[0].keywords}
            calls = {
                imported.get(n.func.id, (mod, n.func.id))
                for n in ast.walk(node)
                if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
            }
            found[(mod, node.name)] = (keywords, calls)
    return found


def test_every_caller_of_a_parallel_kernel_is_compiled_by_the_parallel_pipeline():
    """The rule of `_flags.CALLS_PARALLEL` (numba issue #8578), on the kernels' call graph."""
    kernels = _njit_functions()
    parallel = {k for k, (kw, _) in kernels.items() if kw.get("parallel") == "True"}
    assert ("blocked", "_pair_phases") in parallel and len(parallel) >= 10

    def reaches_parallel(key, path=()):
        return any(
            c in parallel or (c in kernels and c not in path and reaches_parallel(c, (*path, c)))
            for c in kernels[key][1]
        )

    callers = {k for k in kernels if k not in parallel and reaches_parallel(k)}
    assert ("blocked", "advance_verlet_blocked") in callers
    unmarked = sorted(
        k
        for k in callers
        if kernels[k][0].get("parallel") != "CALLS_PARALLEL"
        and kernels[k][0].get("inline") != "'always'"  # inlined: compiled inside its caller
    )
    assert not unmarked
    serial = [("integrate", "advance_gear5"), ("integrate", "advance_verlet"),
              ("neighbors", "build_pairs"), ("fire", "fire_minimize"),
              ("forces", "compute_forces"), ("quasistatic", "fire_walls_held")]  # fmt: skip
    assert not any(reaches_parallel(k) for k in serial)


_CALLERS = """
import numpy as np
from numba import njit, prange
from foamshear._kernels._flags import CALLS_PARALLEL

@njit(cache=True, parallel=True)
def doubled(a):
    out = np.empty(a.shape[0])
    for k in prange(a.shape[0]):
        out[k] = 2.0 * a[k]
    return out

@njit(cache=True, parallel=CALLS_PARALLEL)
def middle(a):
    return doubled(a).sum()

@njit(cache=True, parallel=CALLS_PARALLEL)
def first(a):
    return middle(a)

@njit(cache=True, parallel=CALLS_PARALLEL)
def second(a):
    return middle(a) + 1.0
"""


def test_a_cached_caller_of_a_parallel_kernel_loads_in_the_next_process(tmp_path):
    """Process 1 compiles ``first`` (and the parallel ``doubled``); process 2 compiles
    ``second`` on the cached ``doubled``; process 3 loads ``second`` from the cache.  With plain
    ``@njit(cache=True)`` callers numba 0.68 crashes in process 3 (segmentation fault)."""
    import os
    import subprocess
    import sys

    (tmp_path / "callers_mod.py").write_text(_CALLERS)
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": os.pathsep.join(
        [str(tmp_path), str(PACKAGE.parent), os.environ.get("PYTHONPATH", "")])}  # fmt: skip
    code = "import sys, numpy as np, callers_mod as m; print(getattr(m, sys.argv[1])(np.ones(999)))"
    for name, value in [("first", 1998.0), ("second", 1999.0), ("second", 1999.0),
                        ("first", 1998.0)]:  # fmt: skip
        proc = subprocess.run([sys.executable, "-c", code, name], env=env, capture_output=True,
                              text=True, timeout=300)  # fmt: skip
        assert proc.returncode == 0, (name, proc.returncode, proc.stderr[-500:])
        assert float(proc.stdout) == value

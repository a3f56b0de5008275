"""What two threads can give on this host: the bounds on the threaded engine's speed-up.

Three probes, each timed with 1 and with 2 of numba's threads, alternating, the best of
``--rounds`` rounds (on a shared host the other tenants only ever slow a probe down).  None of
them calls foamshear; they show what the hardware and numba's threading layer allow:

* **region**: an empty parallel loop, launched from compiled code, as the engine's step launches
  its three (`foamshear._kernels.blocked`): the fixed cost of a parallel region [µs].
* **chain**: a floating-point dependency chain, one task per thread (1 thread: one task;
  2 threads: two equal tasks, one each).  Equal times mean two cores that run side by side at
  full speed; the excess is what the second core loses (another tenant, a slower clock).  This
  bounds the pair loop, which is latency bound.
* **fma**: a vectorised multiply-add over an array in the L1 cache, one task per thread: the
  same reading for work bound by the cores' arithmetic units.  If the two "cores" are
  hyperthreads of one physical core, this takes about twice as long with two tasks.
* **two processes**: the multiply-add and the chain again, in one process pinned to the first
  CPU, then in two pinned to the first two at once: the same question without numba's threads.
* **stream**: the velocity-Verlet update pass of the engine, its arithmetic on four (N, 2)
  arrays (two half kicks, drift, force zeroed, squared displacement from a reference), hot in
  cache, in chunks of 512 rows as the engine's pass: the speed-up of a bandwidth-bound pass at
  the interior sizes of N_t = 20,480 and 81,920.

Usage::

    export NUMBA_CACHE_DIR=$PWD/.numba_cache
    python benchmarks/host_threads.py [--rounds 20]

Run it on a quiet machine; `benchmarks/scaling.py` measures the engine itself.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numba
import numpy as np
from numba import njit, prange

CHUNK = 512
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


@njit(cache=True)
def _chain(x, n):
    for _ in range(n):
        x = (x * 1.0000001 + 1e-9) % 7.0
    return x


@njit(cache=True, parallel=True)
def _chains(out, n):
    for t in prange(out.shape[0]):
        out[t] = _chain(out[t], n)


@njit(cache=True)
def _launch(out, n, calls):
    for _ in range(calls):
        _chains(out, n)


@njit(cache=True, fastmath=FASTMATH)
def _fma(row, n):
    for _ in range(n):
        for i in range(row.shape[0]):
            row[i] = row[i] * 0.999 + 0.001
    return row[0]


@njit(cache=True, parallel=True)
def _fmas(rows, n, calls):
    out = np.zeros(rows.shape[0])
    for t in prange(rows.shape[0]):
        out[t] = _fma(rows[t], n)
    return out


@njit(cache=True, fastmath=FASTMATH, inline="always")
def _update_rows(pos, vel, force, ref, hdt, dt, i0, i1):
    m = 0.0
    for i in range(np.uint64(i0), np.uint64(i1)):
        for a in range(2):
            vel[i, a] += hdt * force[i, a]
            vel[i, a] += hdt * force[i, a]
            pos[i, a] += dt * vel[i, a]
            force[i, a] = 0.0
        dx = pos[i, 0] - ref[i, 0]
        dy = pos[i, 1] - ref[i, 1]
        m = max(m, dx * dx + dy * dy)
    return m


@njit(cache=True, parallel=True)
def _stream(pos, vel, force, ref):
    n = pos.shape[0]
    nch = (n + CHUNK - 1) // CHUNK
    part = np.zeros(nch)
    for c in prange(nch):
        part[c] = _update_rows(pos, vel, force, ref, 0.0, 0.0, c * CHUNK, min(n, (c + 1) * CHUNK))
    return part.max()


@njit(cache=True)
def _streams(pos, vel, force, ref, calls):
    m = 0.0
    for _ in range(calls):
        m = max(m, _stream(pos, vel, force, ref))
    return m


def _probe(name: str, threads: int, arrays: dict[int, list[np.ndarray]]) -> float:
    """One timing of probe ``name`` on ``threads`` threads [µs per parallel loop]."""
    numba.set_num_threads(threads)
    t0 = time.perf_counter()
    if name == "region":
        calls = 200
        _launch(np.ones(threads), 0, calls)
    elif name == "chain":
        calls = 20
        _launch(np.ones(threads), 20_000, calls)
    elif name == "fma":
        calls = 1
        _fmas(np.ones((threads, 1024)), 4000, calls)
    else:  # "stream N"
        calls = 50
        pos, vel, force, ref = arrays[int(name.split()[1])]
        _streams(pos, vel, force, ref, calls)
    return (time.perf_counter() - t0) / calls * 1e6


def _child(kind: str, cpu: int, seconds: float) -> None:
    """One pinned process: the best time of the probe loop ``kind`` over ``seconds`` [ms]."""
    os.sched_setaffinity(0, {cpu})
    row = np.ones(1024)
    _fma(row, 1)
    _chain(1.0, 1)
    best = np.inf
    end = time.time() + seconds
    while time.time() < end:
        t0 = time.perf_counter()
        if kind == "fma":
            _fma(row, 4000)
        else:
            _chain(1.0, 500_000)
        best = min(best, time.perf_counter() - t0)
    print(best * 1e3)


def _processes(kind: str, cpus: list[int]) -> list[float]:
    """The best loop times [ms] of one pinned process per CPU of ``cpus``, all running at once."""
    cmd = [sys.executable, __file__, "--child", kind]
    procs = [subprocess.Popen([*cmd, str(c)], stdout=subprocess.PIPE, text=True) for c in cpus]
    return [float(p.communicate()[0]) for p in procs]


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--rounds", type=int, default=20, help="rounds of each probe (best kept)")
    ap.add_argument("--child", nargs=2, metavar=("KIND", "CPU"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        _child(args.child[0], int(args.child[1]), 3.0)
        return
    if int(numba.config.NUMBA_NUM_THREADS) < 2:  # type: ignore[attr-defined]
        raise SystemExit("error: numba has one thread here (NUMBA_NUM_THREADS); nothing to probe")
    rng = np.random.default_rng(0)
    arrays = {n: [rng.random((n, 2)) for _ in range(4)] for n in (16_338, 65_536)}
    names = ["region", "chain", "fma", *(f"stream {n}" for n in arrays)]
    for name in names:  # compile, or load from the cache
        for th in (1, 2):
            _probe(name, th, arrays)
    best: dict[tuple[str, int], float] = {}
    for _ in range(args.rounds):
        for name in names:
            for th in (1, 2):
                key = (name, th)
                best[key] = min(best.get(key, np.inf), _probe(name, th, arrays))
    print(f"numba {numba.__version__}, threading layer {numba.threading_layer()}, "
          f"best of {args.rounds} rounds\n")  # fmt: skip
    print("| probe | 1 thread [µs] | 2 threads [µs] | reading |")
    print("| --- | --- | --- | --- |")
    r1, r2 = best[("region", 1)], best[("region", 2)]
    print(f"| empty parallel region | {r1:.2f} | {r2:.2f} | a region costs {r2:.1f} µs |")
    c1, c2 = best[("chain", 1)], best[("chain", 2)]
    print(f"| dependency chain, one task per thread | {c1:.1f} | {c2:.1f} | "
          f"two tasks take {100 * (c2 / c1 - 1):+.1f} % of one's time |")  # fmt: skip
    f1, f2 = best[("fma", 1)], best[("fma", 2)]
    print(f"| vector multiply-add in L1, one task per thread | {f1:.1f} | {f2:.1f} | "
          f"two tasks take {100 * (f2 / f1 - 1):+.1f} % of one's time |")  # fmt: skip
    for n in arrays:
        s1, s2 = best[(f"stream {n}", 1)], best[(f"stream {n}", 2)]
        print(f"| update pass, {n} rows | {s1:.1f} | {s2:.1f} | speed-up {s1 / s2:.2f} |")
    cpus = sorted(os.sched_getaffinity(0))[:2]
    if len(cpus) < 2:
        return
    print(
        f"\nTwo processes pinned to CPUs {cpus[0]} and {cpus[1]} (best loop time over 3 s, ms):\n"
    )
    print("| loop | one process alone | both at once | reading |")
    print("| --- | --- | --- | --- |")
    for kind, what in (("fma", "vector multiply-add in L1"), ("chain", "dependency chain")):
        alone = _processes(kind, cpus[:1])[0]
        both = _processes(kind, cpus)
        print(f"| {what} | {alone:.3f} | {both[0]:.3f}, {both[1]:.3f} | "
              f"the slower of the two takes {max(both) / alone:.2f}× the time alone |")  # fmt: skip


if __name__ == "__main__":
    main()

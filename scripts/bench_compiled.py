"""Compile time and memory of dfgym's numba kernels, in fresh processes.

    python scripts/bench_compiled.py

One workload (every env stepped under each built-in controller, their storage functions, and a batched
danger field) run in new Python processes:
- cold: an empty numba cache folder, so every kernel compiles (the first use after install);
- warm: the same folder again, so every kernel loads from the cache (every later process,
  e.g. the spawned workers of ``dfgym eval --jobs``);
- interpreted: ``NUMBA_DISABLE_JIT=1``, the same code run as Python, without numba's compiler
  and compiled code: the baseline of the memory figure.
Printed: wall time of each run and the resident memory (RSS) at its end; the difference
between the warm and the interpreted RSS is what the compiled code costs one env process
(target, issue 12: at most 100 MB). Both import numba; what its import alone adds to that of
NumPy is printed too.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import textwrap
import time

WORKLOAD = textwrap.dedent(
    """
    import resource
    from dfgym._warmup import run_every_kernel
    run_every_kernel(20)
    with open("/proc/self/statm") as f:
        print(int(f.read().split()[1]) * resource.getpagesize() / 2**20)
    """
)


def run(env: dict[str, str]) -> tuple[float, float]:
    """Wall seconds of the workload in a new process and its RSS (MB) at the end."""
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", WORKLOAD], env=env, capture_output=True, text=True, check=True)
    return time.perf_counter() - start, float(out.stdout.split()[-1])


def main() -> None:
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        rows = [("cold (compiles every kernel)", run(env)), ("warm (loads the cache)", run(env)),
                ("interpreted (NUMBA_DISABLE_JIT=1)", run({**env, "NUMBA_DISABLE_JIT": "1"}))]
    imports = {}
    for module in ("numpy", "numba"):
        code = f"import resource, {module}\nwith open('/proc/self/statm') as f: print(int(f.read().split()[1]) * resource.getpagesize() / 2**20)"
        imports[module] = float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout)
    for name, (seconds, rss) in rows:
        print(f"{name:36s} {seconds:6.1f} s   RSS {rss:6.1f} MB")
    print(f"compile time (cold - warm): {rows[0][1][0] - rows[1][1][0]:.1f} s; "
          f"memory of the compiled code (warm - interpreted RSS): {rows[1][1][1] - rows[2][1][1]:+.1f} MB; "
          f"importing numba adds {imports['numba'] - imports['numpy']:.1f} MB to NumPy's")


if __name__ == "__main__":
    main()

"""Time the collision check (algebra.collisions) per position on Miura-ori flexions.

Usage: python3 benchmarks/collisions.py [--repeat 3]

For 3x3, 20x20 and 50x50 faces (9, 400, 2500 faces), N = 20 closed-form
positions of numeric.catalog.miura_ori over its default range: the time of the
static check (each position alone) and of the continuous check (positions and
the interpolated motion between them), per position, best of --repeat runs;
also the faces' smallest distance and the candidate pairs tested.
"""
from __future__ import annotations

import os
import platform
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from algebra.collisions import CollisionOptions, check_collisions  # noqa: E402
from numeric.catalog import miura_ori  # noqa: E402


def _commit():
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=os.path.dirname(os.path.abspath(__file__))).stdout.strip()
    except OSError:
        return "?"


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    repeat = int(argv[argv.index("--repeat") + 1]) if "--repeat" in argv else 3
    N = 20
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
          f"commit {_commit()}; best of {repeat}; Miura-ori, N = {N} positions")
    print(f"{'faces':>6} {'static s/pos':>13} {'continuous s/pos':>17} {'pairs/pos':>10} "
          f"{'hinge cubics':>13} {'closest':>9}  result")
    for n in (3, 20, 50):
        seq = miura_ori(n, n, n_positions=N)
        rows = []
        for opts in (CollisionOptions(continuous=False), CollisionOptions()):
            best, rep = float("inf"), None
            for _ in range(repeat):
                t0 = time.perf_counter()
                rep = check_collisions(seq.positions, seq.faces, opts)
                best = min(best, time.perf_counter() - t0)
            rows.append((best / N, rep))
        (ts, _), (tc, rc) = rows
        print(f"{n * n:>6} {ts:>13.4f} {tc:>17.4f} {rc.pairs_tested / N:>10.0f} {rc.hinge_cubics_solved / N:>13.1f} "
              f"{rc.closest_approach['gap']:>9.3f}  {rc.status}")


if __name__ == "__main__":
    main()

"""The cost of calling ``plan`` from Python on the demo, against the same library call from Rust.

    python python/examples/plan_overhead.py [--reps 200]

Starts ``cargo run --release --example plan_overhead`` (in ``python/``), which times library calls
on request, and alternates them with the same calls from Python, one Rust call then one Python
call, so that the load of a shared machine falls on both alike. Reports the fastest call of each
(the best estimate of the cost itself: load only ever adds time), the medians, and the median of
the per-pair ratios. The Python timings include building the ``Plan`` (both paths
converted to numpy arrays) and reading the arrays:

- ``plan``: ``scenario.plan(delta)`` on a scenario whose loss map is already computed (as when a
  notebook plans several deltas on one scenario);
- ``scenario+plan``: ``Scenario.preset("demo", bs=25, seed=11).plan(delta)``, the map included.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import time
from pathlib import Path

import trackplan

HERE = Path(__file__).resolve().parent.parent
CASES = [("plan", 0.1), ("plan", 0.9), ("scenario+plan", 0.1), ("scenario+plan", 0.9)]


def python_call(case: str, delta: float, scenario: trackplan.Scenario) -> float:
    start = time.perf_counter()
    if case == "plan":
        p = scenario.plan(delta=delta)
    else:
        p = trackplan.Scenario.preset("demo", bs=25, seed=11).plan(delta=delta)
    p.path.x, p.path.y, p.path.z, p.shortest.x  # the arrays, as a caller reads them
    return (time.perf_counter() - start) * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--reps", type=int, default=200)
    args = parser.parse_args()
    subprocess.run(["cargo", "build", "--release", "--quiet", "--example", "plan_overhead"],
                   cwd=HERE, check=True)
    rust = subprocess.Popen(["cargo", "run", "--release", "--quiet", "--example", "plan_overhead"],
                            cwd=HERE, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def rust_call(case: str, delta: float) -> float:
        rust.stdin.write(f"{case} {delta}\n")
        rust.stdin.flush()
        return float(rust.stdout.readline())

    scenario = trackplan.Scenario.preset("demo", bs=25, seed=11)
    scenario.coverage()  # the loss map once, as the Rust `plan` case has it
    times = {c: ([], []) for c in CASES}
    for case in CASES:  # warm-up
        rust_call(*case), python_call(*case, scenario)
    for _ in range(args.reps):
        for case in CASES:
            rs, py = times[case]
            rs.append(rust_call(*case))
            py.append(python_call(*case, scenario))
    rust.stdin.close()
    rust.wait()
    print(f"{args.reps} interleaved pairs per case")
    print(f"{'':<20} {'fastest call (ms)':^28} {'median (ms)':^28} {'pairs':>7}")
    print(f"{'case':<14} {'delta':>5} {'rust':>8} {'python':>8} {'overhead':>9}  "
          f"{'rust':>8} {'python':>8} {'overhead':>9} {'median':>7}")
    for case in CASES:
        rs, py = times[case]
        rmin, pmin = min(rs), min(py)
        rmed, pmed = statistics.median(rs), statistics.median(py)
        pairs = statistics.median(p / r for r, p in zip(rs, py))
        print(f"{case[0]:<14} {case[1]:>5} {rmin:>8.3f} {pmin:>8.3f} "
              f"{100 * (pmin - rmin) / rmin:>8.1f}%  {rmed:>8.3f} {pmed:>8.3f} "
              f"{100 * (pmed - rmed) / rmed:>8.1f}% {100 * (pairs - 1):>6.1f}%")


if __name__ == "__main__":
    main()

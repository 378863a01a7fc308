"""Fig. 5 of the paper from Python: mean planned path length against the number of base stations,
one curve per delta, with 95% bootstrap intervals, from ``trackplan.sweep``.

    python python/examples/fig5.py --out docs/figures/python-fig5.png

Notebook style: each step is a plain statement that can be pasted into a cell. The numbers are the
ones ``trackplan sweep`` writes to ``summary.csv`` (same seeds, same layouts, same planner).
"""

from __future__ import annotations

import argparse
import time

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt
import numpy as np

import trackplan

parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
parser.add_argument("--preset", default="demo", choices=trackplan.PRESETS)
parser.add_argument("--runs", type=int, default=20, help="random layouts per station count")
parser.add_argument("--seed", type=int, default=1, help="base seed of the layouts")
parser.add_argument("--out", default="fig5.png", help="the picture (PNG)")
args = parser.parse_args()

# The sweep: 7 station counts x 4 deltas x `runs` layouts, the coverage of each layout computed once.
station_counts = [5, 10, 15, 20, 25, 30, 35]
deltas = [0.2, 0.4, 0.6, 0.8]
start = time.perf_counter()
summary = trackplan.sweep(args.preset, bs=station_counts, deltas=deltas, runs=args.runs,
                          seed=args.seed)
elapsed = time.perf_counter() - start
print(f"{summary.nrows} cells of {args.runs} runs in {elapsed:.1f} s")

# With pandas installed, the same table as a DataFrame:
#   df = summary.to_pandas(); df.pivot(index="bs", columns="delta", values="mean_length_m")

fig, ax = plt.subplots(figsize=(7.5, 5.0), dpi=120)
for delta in deltas:
    cell = summary["delta"] == delta
    bs = summary["bs"][cell]
    mean = summary["mean_length_m"][cell]
    low, high = summary["ci95_low_m"][cell], summary["ci95_high_m"][cell]
    shown = ~np.isnan(mean)  # a cell without any feasible run has no mean (NaN)
    ax.errorbar(bs[shown], mean[shown],
                yerr=[mean[shown] - low[shown], high[shown] - mean[shown]],
                marker="o", capsize=3, label=f"delta = {delta}")
ax.set_xlabel("number of base stations")
ax.set_ylabel("planned path length (m), mean and 95% interval")
ax.set_title(f"Fig. 5: path length vs number of BSs (preset {args.preset}, {args.runs} runs)")
ax.set_xticks(station_counts)
ax.grid(True, alpha=0.3)
ax.legend()
fig.tight_layout()
fig.savefig(args.out)
print(f"wrote {args.out}")

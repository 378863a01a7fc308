"""trackplan: plans UAV flights that stay trackable over terrestrial wireless networks.

A drone flies from O to D and reports its position every T seconds over the base stations below
it. trackplan cuts the area into hexagonal Area Units (AUs), estimates each AU's packet loss from
the stations, and finds the fastest path whose expected ratio of delivered position messages is
at least delta, proven optimal (or proven infeasible), beside the shortest path.

Everything is computed by the Rust library (the same code as the ``trackplan`` command)::

    import trackplan
    sc = trackplan.Scenario.preset("demo", bs=25, seed=11)
    cov = sc.coverage()               # Table of numpy columns; cov.to_pandas() with pandas
    plan = sc.plan(delta=0.9)         # Plan: status, path.x / .y / .z, delivery_ratio, ...
    table = trackplan.sweep("demo", bs=[5, 15, 25], deltas=[0.2, 0.8], runs=5)

Refused input raises ``ValueError`` with the library's message, which names the field. Long calls
release the GIL and can be interrupted with Ctrl-C (see ``Scenario.plan`` and ``sweep``).
"""

from ._table import Table
from ._trackplan import (
    DEFAULT_PLAN_BUDGET_MS,
    DEFAULT_SEED,
    DEFAULT_STATION_COUNT,
    DEFAULT_SWEEP_BUDGET_LABELS,
    PRESETS,
    Path,
    Plan,
    Scenario,
    SolveStats,
    __version__,
    sweep,
)

__all__ = [
    "DEFAULT_PLAN_BUDGET_MS",
    "DEFAULT_SEED",
    "DEFAULT_STATION_COUNT",
    "DEFAULT_SWEEP_BUDGET_LABELS",
    "PRESETS",
    "Path",
    "Plan",
    "Scenario",
    "SolveStats",
    "Table",
    "__version__",
    "sweep",
]

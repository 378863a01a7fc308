"""Sweeps from Python give the CLI's runs.csv and summary.csv, and can be interrupted."""

from __future__ import annotations

import _thread
import csv
import math
import threading

import numpy as np
import pytest

import trackplan
from conftest import require_module

SUMMARY = ["bs", "delta", "runs", "feasible_share", "proven_share", "mean_length_m",
           "median_length_m", "ci95_low_m", "ci95_high_m", "mean_ratio_to_shortest"]
RUNS = ["bs", "run", "seed", "delta", "status", "hops", "length_m", "delay_s", "delivery_ratio",
        "shortest_length_m", "lower_bound_hops", "solve_ms"]
DECIMALS = {"feasible_share": 4, "proven_share": 4, "mean_ratio_to_shortest": 4}


def read_csv(path):
    with path.open() as f:
        return list(csv.DictReader(f))


def check_column(name, column, texts):
    """`column` against the CLI's text cells: empty is NaN / -1, numbers at the file's precision."""
    if column.dtype.kind in "iu":
        np.testing.assert_array_equal(column, [int(t) if t else -1 for t in texts], err_msg=name)
    elif column.dtype.kind == "f":
        expected = np.array([float(t) if t else math.nan for t in texts])
        atol = 0.5 * 10 ** -DECIMALS.get(name, 3) * 1.000001
        np.testing.assert_allclose(column, expected, rtol=0, atol=atol, equal_nan=True,
                                   err_msg=name)
    else:
        assert list(column) == texts, name


@pytest.mark.parametrize("preset", ["demo", "paper"])
def test_sweep_is_the_cli_sweep(cli, tmp_path, preset):
    out = tmp_path / "sweep"
    cli("sweep", "--preset", preset, "--bs", "5,15", "--delta", "0.3,0.9", "--runs", "3",
        "--seed", "4", "--no-timing", "--jobs", "2", "--out", str(out))
    summary = trackplan.sweep(preset, bs=[5, 15], deltas=[0.3, 0.9], runs=3, seed=4)
    runs = trackplan.sweep(preset, bs="5,15", deltas="0.3,0.9", runs=3, seed=4, table="runs")
    assert summary.columns == SUMMARY and runs.columns == RUNS
    cli_summary, cli_runs = read_csv(out / "summary.csv"), read_csv(out / "runs.csv")
    assert summary.nrows == len(cli_summary) == 4
    assert runs.nrows == len(cli_runs) == 12
    for name in SUMMARY:
        check_column(name, summary[name], [r[name] for r in cli_summary])
    for name in RUNS:
        check_column(name, runs[name], [r[name] for r in cli_runs])


def test_dtypes_missing_values_and_pandas():
    runs = trackplan.sweep("demo", bs=[5], deltas=[0.5, 1.0], runs=2, seed=1, table="runs")
    n = runs.nrows
    assert n == 4
    for name in ["bs", "run", "hops", "lower_bound_hops"]:
        assert runs[name].dtype == np.int64 and runs[name].shape == (n,)
    assert runs["seed"].dtype == np.uint64
    assert runs["status"].dtype.kind == "U"
    for name in ["delta", "length_m", "delay_s", "delivery_ratio", "shortest_length_m", "solve_ms"]:
        assert runs[name].dtype == np.float64 and runs[name].shape == (n,)
    assert np.isnan(runs["solve_ms"]).all()  # no timing unless asked
    no_path = runs["status"] == "infeasible"
    assert no_path.any()  # delta 1 on 5 demo stations
    assert (runs["hops"][no_path] == -1).all() and np.isnan(runs["length_m"][no_path]).all()
    timed = trackplan.sweep("demo", bs=[5], deltas=[0.5], runs=1, timing=True, table="runs")
    assert (timed["solve_ms"] >= 0).all()
    pd = require_module("pandas")
    df = trackplan.sweep("demo", bs=[5, 10], deltas=[0.5], runs=2).to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == SUMMARY and len(df) == 2


def test_a_scenario_object_is_swept_with_its_settings():
    sc = trackplan.Scenario.preset("demo").with_altitude(30.0)
    high = trackplan.sweep(sc, bs=[10], deltas=[0.9], runs=3, table="runs")
    low = trackplan.sweep("demo", bs=[10], deltas=[0.9], runs=3, table="runs")
    np.testing.assert_array_equal(high["seed"], low["seed"])  # the same layouts...
    assert not np.array_equal(high["hops"], low["hops"])  # ...flown higher, with longer paths
    assert (high["hops"] >= low["hops"]).all()


def test_the_thread_count_does_not_change_the_answer():
    one = trackplan.sweep("demo", bs=[5, 10], deltas=[0.7], runs=4, jobs=1)
    two = trackplan.sweep("demo", bs=[5, 10], deltas=[0.7], runs=4, jobs=2)
    for name in SUMMARY:
        np.testing.assert_array_equal(one[name], two[name])


@pytest.mark.parametrize(
    "kwargs,field",
    [
        ({"deltas": [0.5, 1.5]}, r"deltas\[1\]"),
        ({"deltas": "0.5..x"}, "deltas"),
        ({"bs": [5, 0]}, r"bs\[1\]"),
        ({"bs": [2.5]}, r"bs\[0\]"),
        ({"runs": 0}, "runs"),
        ({"bs": [5, 5]}, "bs: 5 is given twice"),
        ({"deltas": [0.5, 0.5]}, "deltas: 0.5 is given twice"),
        ({"seed": -1}, "seed"),
        ({"jobs": 0}, "jobs"),
        ({"budget_labels": -1}, "budget_labels"),
        ({"table": "rows"}, "table"),
    ],
)
def test_bad_arguments_name_the_field(kwargs, field):
    args = {"bs": [5], "deltas": [0.5], "runs": 1} | kwargs
    with pytest.raises(ValueError, match=field):
        trackplan.sweep("demo", **args)


def test_bad_scenarios_are_refused():
    with pytest.raises(ValueError, match="unknown preset"):
        trackplan.sweep("moon", bs=[5], deltas=[0.5], runs=1)
    with pytest.raises(TypeError, match="scenario"):
        trackplan.sweep(42, bs=[5], deltas=[0.5], runs=1)  # type: ignore[arg-type]


def test_ctrl_c_stops_a_sweep_between_layouts(sigint_handler):
    # A sweep of hundreds of layouts; a simulated Ctrl-C a moment after it starts.
    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            trackplan.sweep("demo", bs=[5], deltas=[0.9], runs=2000, jobs=2)
    finally:
        timer.cancel()
    # The module is still usable afterwards.
    assert trackplan.sweep("demo", bs=[5], deltas=[0.5], runs=1).nrows == 1

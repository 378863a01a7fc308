"""Scenarios with buildings (and so terrain, through the same library function): Python computes
the CLI's map over them, and sweeps refuse them rather than compute flat maps."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import trackplan

# A 30 m block at the centre of the demo's 250 m square, in the area's metres.
BLOCK = (
    '{"type":"FeatureCollection","features":[{"type":"Feature","id":"block",'
    '"properties":{"height":"30 m"},"geometry":{"type":"Polygon","coordinates":'
    "[[[95,95],[155,95],[155,155],[95,155],[95,95]]]}}]}"
)


def scenario_with_buildings(cli, tmp_path):
    text = cli("scenario", "--preset", "demo", "--bs", "4")
    (tmp_path / "b.geojson").write_text(BLOCK)
    path = tmp_path / "s.toml"
    path.write_text(text + '\n[buildings]\nfile = "b.geojson"\ncrs = "local"\n')
    return path


def test_buildings_apply_in_python_as_in_the_cli(cli, tmp_path):
    path = scenario_with_buildings(cli, tmp_path)
    cli("coverage", str(path), "--out", str(tmp_path / "c.csv"))
    with (tmp_path / "c.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert "obstruction_db" in rows[0]
    cov = trackplan.Scenario.from_toml(path).coverage()
    flat = trackplan.Scenario.preset("demo", bs=4).coverage()
    np.testing.assert_allclose(cov["sinr_db"], [float(r["sinr_db"]) for r in rows], rtol=0, atol=5e-5)
    np.testing.assert_array_equal(cov["p_loss"], [float(r["p_loss"]) for r in rows])
    # The block lowers the SINR behind it: the map is not the flat one.
    assert (cov["sinr_db"] < flat["sinr_db"] - 3.0).any()
    # A derived scenario keeps its maps.
    higher = trackplan.Scenario.from_toml(path).with_delta(0.5).coverage()
    np.testing.assert_array_equal(higher["sinr_db"], cov["sinr_db"])


def test_a_missing_buildings_file_is_refused_naming_it(cli, tmp_path):
    path = scenario_with_buildings(cli, tmp_path)
    (tmp_path / "b.geojson").unlink()
    with pytest.raises(ValueError, match="buildings.file: cannot read .*b.geojson"):
        trackplan.Scenario.from_toml(path)


def test_sweeps_refuse_maps(cli, tmp_path):
    path = scenario_with_buildings(cli, tmp_path)
    with pytest.raises(ValueError, match="sweeps do not apply"):
        trackplan.sweep(trackplan.Scenario.from_toml(path), bs=[4], deltas=[0.5], runs=1)

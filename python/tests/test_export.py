"""Mission files from Python are the CLI's, byte for byte."""

from __future__ import annotations

import pytest

import trackplan

FORMATS = ["mission.plan", "mission.waypoints", "mission.kml", "mission.geojson"]


@pytest.mark.parametrize("name", FORMATS)
def test_export_with_the_scenario_origin_is_the_cli_file(cli, tmp_path, geo_toml, name):
    cli_file, py_file = tmp_path / f"cli-{name}", tmp_path / f"py-{name}"
    cli("plan", str(geo_toml), "--export", str(cli_file))
    trackplan.Scenario.from_toml(geo_toml).plan().export(py_file)
    assert py_file.read_bytes() == cli_file.read_bytes()


def test_export_with_an_origin_argument_is_the_cli_file(cli, tmp_path):
    cli_file, py_file = tmp_path / "cli.plan", tmp_path / "py.plan"
    cli("plan", "--preset", "demo", "--bs", "25", "--seed", "11", "--delta", "0.9",
        "--export", str(cli_file), "--origin", "48.137,11.575")
    plan = trackplan.Scenario.preset("demo", bs=25, seed=11).plan(delta=0.9)
    plan.export(str(py_file), origin=(48.137, 11.575))
    assert py_file.read_bytes() == cli_file.read_bytes()


def test_export_errors_name_what_is_missing(tmp_path):
    plan = trackplan.Scenario.preset("demo", bs=25, seed=11).plan(delta=0.9)
    with pytest.raises(ValueError, match="origin"):
        plan.export(tmp_path / "m.plan")
    with pytest.raises(ValueError, match="unknown mission extension"):
        plan.export(tmp_path / "m.txt", origin=(48.0, 11.0))
    with pytest.raises(ValueError, match="origin: origin latitude"):
        plan.export(tmp_path / "m.plan", origin=(123.0, 11.0))
    infeasible = trackplan.Scenario.preset("demo", bs=5, seed=1).plan(delta=1.0)
    with pytest.raises(ValueError, match="no planned path"):
        infeasible.export(tmp_path / "m.kml", origin=(48.0, 11.0))
    assert not list(tmp_path.iterdir())
    with pytest.raises(FileNotFoundError):
        plan.export(tmp_path / "no" / "such" / "m.plan", origin=(48.0, 11.0))

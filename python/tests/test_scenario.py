"""Scenarios: presets, TOML in and out, and errors that name the field."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import trackplan


@pytest.mark.parametrize("preset,bs,seed", [("demo", 25, 11), ("paper", 7, 99)])
def test_to_toml_is_the_cli_scenario_file(cli, preset, bs, seed):
    expected = cli("scenario", "--preset", preset, "--bs", str(bs), "--seed", str(seed))
    assert trackplan.Scenario.preset(preset, bs=bs, seed=seed).to_toml() == expected


def test_preset_defaults_are_the_cli_defaults(cli):
    assert trackplan.Scenario.preset("paper").to_toml() == cli("scenario", "--preset", "paper")
    sc = trackplan.Scenario.preset("demo")
    assert sc.station_count == trackplan.DEFAULT_STATION_COUNT == 25
    assert sc.seed == trackplan.DEFAULT_SEED == 7
    assert trackplan.PRESETS == ["paper", "demo", "city"]


def test_from_toml_reads_text_and_paths(tmp_path, geo_toml):
    sc = trackplan.Scenario.preset("demo", bs=9, seed=4)
    text = sc.to_toml()
    back = trackplan.Scenario.from_toml(text)
    # The same scenario (the written AMC table reads back as an explicit table, whose comment
    # differs, so compare what it computes and a second round trip).
    assert back.plan(delta=0.9).to_json().replace('"demo"', '"x"') == sc.plan(
        delta=0.9).to_json().replace('"demo"', '"x"')
    np.testing.assert_array_equal(back.coverage()["p_loss"], sc.coverage()["p_loss"])
    file = tmp_path / "s.toml"
    file.write_text(back.to_toml())
    assert trackplan.Scenario.from_toml(file).to_toml() == back.to_toml()
    assert trackplan.Scenario.from_toml(str(file)).to_toml() == back.to_toml()
    geo = trackplan.Scenario.from_toml(geo_toml)
    assert geo.name == "golden-geo" and geo.origin == (45.0, 10.0)
    assert geo.area == (300.0, 200.0, 5.0)
    assert sc.origin is None


def test_attributes_and_derived_scenarios():
    sc = trackplan.Scenario.preset("paper", bs=5, seed=2)
    assert (sc.name, sc.seed, sc.delta, sc.altitude_m) == ("paper", 2, 0.5, 10.0)
    assert sc.with_delta(0.8).delta == 0.8 and sc.delta == 0.5
    assert sc.with_altitude(30.0).altitude_m == 30.0
    assert "Scenario(name=\"paper\"" in repr(sc)


@pytest.mark.parametrize(
    "toml,field",
    [
        ("[mission]\ndelta = 1.5\n", "mission.delta"),
        ("[mission]\ndelta = 0.0\n", "mission.delta"),
        ("[area]\nau_radius_m = -1.0\n", "area.au_radius_m"),
        ("[uav]\naltitude_m = nan\n", "uav.altitude_m"),
        ("[mission]\norigin_m = [-5.0, 0.0]\n", "mission.origin_m"),
        ("[area]\nwidth = 3.0\n", "width"),
    ],
)
def test_bad_files_raise_value_error_naming_the_field(toml, field):
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        trackplan.Scenario.from_toml(toml + "[stations]\nrandom = { count = 3 }\n")


def test_a_bad_file_is_named_in_the_message(tmp_path):
    file = tmp_path / "bad.toml"
    file.write_text("[mission]\ndelta = 2.0\n[stations]\nrandom = { count = 3 }\n")
    with pytest.raises(ValueError, match=r"bad\.toml: mission\.delta: must be in \(0, 1\], got 2"):
        trackplan.Scenario.from_toml(file)
    with pytest.raises(FileNotFoundError, match="missing.toml"):
        trackplan.Scenario.from_toml(tmp_path / "missing.toml")
    with pytest.raises(FileNotFoundError):
        trackplan.Scenario.from_toml("missing.toml")


def test_bad_preset_arguments_name_the_field():
    with pytest.raises(ValueError, match="unknown preset `moon`"):
        trackplan.Scenario.preset("moon")
    with pytest.raises(ValueError, match="stations.random.count"):
        trackplan.Scenario.preset("demo", bs=0)
    with pytest.raises(ValueError, match="bs: must be >= 0"):
        trackplan.Scenario.preset("demo", bs=-3)
    with pytest.raises(ValueError, match="seed: must be >= 0"):
        trackplan.Scenario.preset("demo", seed=-1)
    with pytest.raises(ValueError, match="mission.delta"):
        trackplan.Scenario.preset("demo").with_delta(math.inf)


def test_bad_plan_arguments_name_the_field():
    sc = trackplan.Scenario.preset("demo", bs=5, seed=0)
    for bad in (0.0, 1.5, math.nan):
        with pytest.raises(ValueError, match="delta"):
            sc.plan(delta=bad)
    with pytest.raises(ValueError, match="budget_ms"):
        sc.plan(budget_ms=-1)
    with pytest.raises(ValueError, match="budget_labels"):
        sc.plan(budget_labels=-5)


def test_scenarios_cannot_be_built_directly():
    with pytest.raises(TypeError):
        trackplan.Scenario()  # type: ignore[call-arg]
    assert isinstance(Path(trackplan.__file__), Path)

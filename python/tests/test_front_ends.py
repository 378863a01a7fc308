"""One planning path: Python plans what the CLI plans, 3-D flights included.

The same scenario files as the Rust test `tests/cli/front_ends.rs` (the paper and demo presets, the
demo's 3-D flight with its battery and no-fly zone, a cellular scenario, a scenario of two networks,
LTE and WiFi): `Plan.to_json()` is the
CLI's `--out` file byte for byte, `Plan.export()` the CLI's `--export` mission, and a 3-D plan's
path carries its altitudes, speeds and times.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import trackplan

GEO = "\n[geo]\norigin_lat_deg = 48.137\norigin_lon_deg = 11.575\n"


def _with_geo(path: Path, text: str) -> Path:
    if "\n[geo]" not in text:
        text += GEO
    path.write_text(text)
    return path


def _lte_and_wifi(city: str) -> str:
    """The city's text as two networks: its LTE as `lte`, 40 random WiFi stations as `wifi`
    (as `lte_and_wifi` in tests/cli/common/mod.rs)."""
    text = city.replace("au_radius_m = 10.0", "au_radius_m = 40.0", 1)
    radio_at, mission_at = text.index("[radio]\n"), text.index("[mission]")
    stations_at = text.index("[stations]\n")
    radio = text[radio_at + len("[radio]\n") : mission_at]
    stations = (
        text[stations_at + len("[stations]\n") :]
        .replace("[stations.sectors]", "[networks.stations.sectors]")
        .replace("[[stations.list]]", "[[networks.stations.list]]")
    )
    return (
        text[:radio_at]
        + text[mission_at:stations_at]
        + '[[networks]]\nname = "lte"\n[networks.radio]\n'
        + radio
        + "[networks.stations]\n"
        + stations
        + '\n[[networks]]\nname = "wifi"\n[networks.radio]\nfrequency_hz = 2.4e9\n'
        + "[networks.stations]\nantenna_gain_dbi = 0.0\nrandom = { count = 40, seed = 3 }\n"
    )


def _scenario(cli, tmp_path: Path, kind: str) -> Path:
    if kind == "two-networks":
        text = _lte_and_wifi(cli("scenario", "--preset", "city"))
    elif kind in ("paper", "demo"):
        text = cli("scenario", "--preset", kind, "--bs", "25", "--seed", "11")
    elif kind == "city":
        text = cli("scenario", "--preset", "city").replace(
            "au_radius_m = 10.0", "au_radius_m = 40.0", 1
        )
        assert "au_radius_m = 40.0" in text
    else:
        cli("demo", "--out", str(tmp_path / "demo"))
        text = (tmp_path / "demo" / "scenario-3d.toml").read_text()
    return _with_geo(tmp_path / f"{kind}.toml", text)


@pytest.mark.parametrize(
    "kind, delta",
    [("paper", 0.9), ("demo", 0.9), ("city-3d", 0.9), ("city", 0.8), ("two-networks", 0.95)],
)
def test_python_plans_and_exports_what_the_cli_does(cli, tmp_path, kind, delta):
    path = _scenario(cli, tmp_path, kind)
    cli("plan", str(path), "--delta", str(delta), "--out", str(tmp_path / "cli.json"), "--no-timing")
    cli("plan", str(path), "--delta", str(delta), "--export", str(tmp_path / "cli.plan"))
    plan = trackplan.Scenario.from_toml(path).plan(delta=delta)
    assert plan.to_json() == (tmp_path / "cli.json").read_text()
    plan.export(tmp_path / "py.plan")
    assert (tmp_path / "py.plan").read_bytes() == (tmp_path / "cli.plan").read_bytes()


def test_a_3d_plan_has_altitudes_speeds_times_and_every_layer(cli, tmp_path):
    scenario = trackplan.Scenario.from_toml(_scenario(cli, tmp_path, "city-3d"))
    plan = scenario.plan(delta=0.9)
    path = plan.path
    assert path.z[0] == 0.0 and path.z[-1] == 0.0
    assert set(np.unique(path.z[1:-1])) <= {30.0, 60.0, 90.0, 120.0}
    assert path.t[0] == 0.0 and abs(path.t[-1] - plan.delay_s) < 1e-9 * plan.delay_s
    assert path.speed[0] == 0.0 and (path.speed[1:] > 0).all()
    assert plan.lower_bound_s is not None and plan.lower_bound_s <= plan.delay_s * (1 + 1e-9)
    assert plan.energy_j > 0 and plan.battery_left_wh is not None
    table = scenario.coverage()
    altitudes = np.unique(table["altitude_m"])
    assert list(altitudes) == [30.0, 60.0, 90.0, 120.0]
    assert len(table["id"]) == 4 * (len(table["id"]) // 4)


def test_a_fixed_layout_preset_refuses_a_station_count_as_the_cli_does():
    with pytest.raises(ValueError, match="bs: the city preset has a fixed layout of stations"):
        trackplan.Scenario.preset("city", bs=5)
    assert trackplan.Scenario.preset("city").station_count == 19

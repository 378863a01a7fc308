"""Real MAVLink clients read the missions trackplan writes, and PX4's and ArduPilot's mission
feasibility rules (re-implemented from their source) check them.

Usage: python3 mission_clients.py MANIFEST.json

MANIFEST lists missions: [{"plan": "a.plan", "waypoints": "a.waypoints", "firmware": "px4",
"vehicle": "fixed-wing", "parameters": {"FW_LND_ANG": 5.0, ...}}, ...].

For every `.plan`:
1. MAVSDK's QGroundControl importer (`MissionRaw.import_qgroundcontrol_mission`) reads it; its
   items must be the file's, field by field (latitude and longitude as 1e-7 degree integers);
2. MAVSDK uploads them over the MAVLink mission protocol to a MAVSDK autopilot (a
   `MissionRawServer` in this process, UDP on 127.0.0.1 only) which must receive them unchanged;
3. the feasibility rules of the firmware and vehicle hold.
For every `.waypoints`: MAVProxy loads it (`wp load`) and uploads it to the same autopilot, which
must receive the file's items (home, line 0, is not uploaded as an item by ArduPilot's rules but
MAVProxy sends it as item 0).

Prints each failure and a count of the checks; exits 1 on any failure.
"""

import json
import math
import os
import shutil
import subprocess
import sys
import threading
import time

from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.mission_raw import MissionRaw
from mavsdk.plugins.mission_raw_server import MissionRawServer

NAV = {16, 20, 21, 22, 84, 85}
POSITION = {16, 21, 22, 84, 85}
# PX4 FeasibilityChecker::checkMissionItemValidity: the commands a PX4 mission may hold (those
# trackplan could write are a subset; the rest of PX4's list is not needed here).
PX4_SUPPORTED = {16, 17, 19, 20, 21, 22, 31, 84, 85, 93, 112, 177, 178, 179, 183, 189, 3000}
FAILURES = []
PASSES = [0]


def check(ok, what):
    if ok:
        PASSES[0] += 1
    else:
        FAILURES.append(what)
        print("FAIL", what, flush=True)


def file_items(plan):
    """The .plan's items as MISSION_ITEM_INT tuples (NaN for null)."""
    out = []
    for i, it in enumerate(plan["mission"]["items"]):
        p = [math.nan if v is None else float(v) for v in it["params"]]
        has_pos = it["command"] in POSITION
        x = round(p[4] * 1e7) if has_pos else int(p[4])
        y = round(p[5] * 1e7) if has_pos else int(p[5])
        out.append((i, it["frame"], it["command"], 1 if it["autoContinue"] else 0,
                    p[0], p[1], p[2], p[3], x, y, p[6]))
    return out


def same_float(a, b):
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    # MAVLink params are float32.
    return abs(a - b) <= 1e-6 * max(1.0, abs(a))


def same_items(a, b, what):
    check(len(a) == len(b), f"{what}: {len(a)} items vs {len(b)}")
    for i, (x, y) in enumerate(zip(a, b)):
        ok = x[:4] == y[:4] and x[8:10] == y[8:10] and all(
            same_float(u, v) for u, v in zip(x[4:8] + x[10:], y[4:8] + y[10:]))
        check(ok, f"{what}: item {i}: {x} vs {y}")


def sdk_tuple(it):
    return (it.seq, it.frame, it.command, it.autocontinue, it.param1, it.param2, it.param3,
            it.param4, it.x, it.y, it.z)


def feasibility(plan, entry, what):
    """PX4 FeasibilityChecker and ArduPilot AP_Mission rules that apply to these missions."""
    items = plan["mission"]["items"]
    params = entry.get("parameters", {})
    firmware, vehicle = entry["firmware"], entry["vehicle"]
    cmds = [it["command"] for it in items]
    p = [[math.nan if v is None else v for v in it["params"]] for it in items]
    # NaN only where allowed: param4 (yaw) of navigation items with a position.
    for i, it in enumerate(items):
        for k, v in enumerate(p[i]):
            if math.isnan(v):
                check(k == 3 and it["command"] in POSITION,
                      f"{what}: item {i} command {it['command']} param{k + 1} is NaN")
    # Take-off first: no item with a position before it (PX4 checkTakeoff); the first navigation
    # command is a take-off (ArduPilot AP_Mission::starts_with_takeoff_cmd skips DO items).
    first_nav = next(i for i, c in enumerate(cmds) if c in NAV)
    check(cmds[first_nav] in (22, 84), f"{what}: first navigation item is {cmds[first_nav]}")
    # PX4: the take-off altitude minus 1 m is at least the acceptance radius (NAV_ACC_RAD unless
    # the item has its own).
    if firmware == "px4":
        for i, c in enumerate(cmds):
            check(c in PX4_SUPPORTED, f"{what}: PX4 does not support command {c}")
            if c in (22, 84):
                acc = p[i][1] if p[i][1] > 1e-3 else params.get("NAV_ACC_RAD", 10.0)
                check(p[i][6] - 1.0 >= acc,
                      f"{what}: take-off at {p[i][6]} m with acceptance radius {acc} m")
    # DO_CHANGE_SPEED: a known speed type, a positive speed; types 2 and 3 only on ArduCopter
    # (ArduPlane and PX4 ignore them).
    for i, c in enumerate(cmds):
        if c == 178:
            check(p[i][0] in (0, 1, 2, 3) and p[i][1] > 0, f"{what}: speed item {i} {p[i]}")
            if p[i][0] >= 2:
                check(firmware == "ardupilot" and vehicle == "multirotor",
                      f"{what}: climb/descent speed item for {firmware} {vehicle}")
    # Fixed-wing and VTOL landings (PX4 checkFixedWingLanding): at most one DO_LAND_START, before
    # the approach item, none before an RTL.
    if vehicle in ("fixed-wing", "vtol"):
        starts = [i for i, c in enumerate(cmds) if c == 189]
        check(len(starts) <= 1, f"{what}: {len(starts)} DO_LAND_START")
        lands = [i for i, c in enumerate(cmds) if c in (21, 85)]
        for s in starts:
            check(bool(lands) and s < lands[-1] - 1, f"{what}: DO_LAND_START at {s}, land {lands}")
            check(20 not in cmds[s:], f"{what}: RTL after DO_LAND_START")
    # VTOL transitions. PX4 (navigator/mission.cpp, Mission::handleTakeoff) transitions to
    # fixed-wing at the end of NAV_VTOL_TAKEOFF and (Mission::handleLanding) flies to a
    # NAV_VTOL_LAND as a fixed-wing and transitions back there; ArduPlane (quadplane.cpp,
    # QuadPlane::verify_vtol_takeoff, in_vtol_auto) starts the forward transition when the take-off
    # ends and flies NAV_WAYPOINTs as a fixed-wing unless a DO_VTOL_TRANSITION to MC
    # (MAV_VTOL_STATE_MC = 3, handle_do_vtol_transition) set vtol_mode; NAV_VTOL_LAND runs the
    # quad-plane's own landing. The rule: a VTOL takes off with NAV_VTOL_TAKEOFF and lands with
    # NAV_VTOL_LAND (NAV_TAKEOFF and NAV_LAND are fixed-wing ones on ArduPlane), every waypoint is
    # flown in forward flight, and a DO_VTOL_TRANSITION (3000) item is only where it changes the
    # state; other vehicles have no VTOL item at all.
    if vehicle == "vtol":
        check(22 not in cmds and 21 not in cmds, f"{what}: a VTOL with NAV_TAKEOFF/NAV_LAND")
        state = "mc"
        for i, c in enumerate(cmds):
            if c == 84:
                state = "fw"
            elif c == 3000:
                to = {3: "mc", 4: "fw"}.get(int(p[i][0]))
                check(to is not None and to != state,
                      f"{what}: DO_VTOL_TRANSITION item {i} to {p[i][0]} in state {state}")
                state = to or state
            elif c == 16:
                check(state == "fw", f"{what}: waypoint {i} flown in hover")
            elif c == 85:
                check(state == "fw", f"{what}: VTOL landing {i} reached in hover")
    else:
        check(not {84, 85, 3000} & set(cmds), f"{what}: VTOL items for a {vehicle}")
    # The fixed-wing approach (PX4 checkFixedWindLandApproach): the item before NAV_LAND is a
    # waypoint above the landing, and the glide slope is within FW_LND_ANG (+0.1 degree).
    if vehicle == "fixed-wing" and 21 in cmds:
        i = cmds.index(21)
        check(cmds[i - 1] == 16, f"{what}: item before the landing is {cmds[i - 1]}")
        a, l = p[i - 1], p[i]
        rel = a[6] - l[6]
        check(rel > 0, f"{what}: approach at {a[6]} m is not above the landing")
        lat = math.radians((a[4] + l[4]) / 2)
        dist = math.hypot((a[4] - l[4]) * 111_132.0,
                          (a[5] - l[5]) * 111_320.0 * math.cos(lat))
        slope = rel / dist if dist > 0 else math.inf
        angle = params.get("FW_LND_ANG", 5.0)
        check(slope <= math.tan(math.radians(angle + 0.1)),
              f"{what}: glide slope {math.degrees(math.atan(slope)):.2f} > {angle} degrees")
        check(189 in cmds, f"{what}: no DO_LAND_START")


class Autopilot:
    """A MAVSDK autopilot (MissionRawServer) that records each mission uploaded to it."""

    def __init__(self, url):
        self.mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
        self.mavsdk.add_any_connection(url)
        self.server = MissionRawServer(self.mavsdk.server_component())
        self.missions = []
        self.event = threading.Event()
        self.server.subscribe_incoming_mission(self._on_mission)

    def _on_mission(self, result, plan, _ud):
        self.missions.append((result, plan.mission_items))
        self.event.set()

    def destroy(self):
        self.server.destroy()
        self.mavsdk.destroy()

    def wait(self, timeout_s):
        ok = self.event.wait(timeout_s)
        self.event.clear()
        return self.missions[-1] if ok else None


def mavsdk_checks(entries, port):
    ap = Autopilot(f"udpout://127.0.0.1:{port}")
    gcs = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    gcs.add_any_connection(f"udpin://127.0.0.1:{port}")
    system = gcs.first_autopilot(10.0)
    check(system is not None, "MAVSDK ground station sees the MAVSDK autopilot")
    if system is None:
        gcs.destroy()
        ap.destroy()
        return
    raw = MissionRaw(system)
    try:
        mavsdk_missions(entries, ap, raw)
    finally:
        # Plugins and systems before their Mavsdk instance (MAVSDK aborts otherwise).
        raw.destroy()
        system.destroy()
        gcs.destroy()
        ap.destroy()


def mavsdk_missions(entries, ap, raw):
    for e in entries:
        what = os.path.basename(e["plan"])
        plan = json.load(open(e["plan"]))
        mine = file_items(plan)
        data = raw.import_qgroundcontrol_mission(e["plan"])
        imported = [sdk_tuple(it) for it in data.mission_items]
        same_items(imported, mine, f"{what}: MAVSDK import")
        check(len(data.geofence_items) > 0, f"{what}: MAVSDK imports the fence")
        raw.upload_mission(data.mission_items)
        got = ap.wait(20.0)
        check(got is not None, f"{what}: the autopilot received the upload")
        if got is not None:
            same_items([sdk_tuple(it) for it in got[1]], mine, f"{what}: uploaded")
        feasibility(plan, e, what)
        print("ok", what, len(mine), "items", flush=True)


def wpl_items(path):
    rows = [l.rstrip("\n").split("\t") for l in open(path)][1:]
    out = []
    for r in rows:
        p = [float(v) for v in r[4:11]]
        cmd, frame = int(r[3]), int(r[2])
        has_pos = cmd in POSITION
        x = int(p[4] * 1e7) if has_pos else int(p[4])
        y = int(p[5] * 1e7) if has_pos else int(p[5])
        out.append((int(r[0]), frame, cmd, int(r[11]), p[0], p[1], p[2], p[3], x, y, p[6]))
    return out


def mavproxy_checks(entries, port):
    exe = shutil.which("mavproxy.py")
    check(exe is not None, "MAVProxy is installed")
    if exe is None:
        return
    ap = Autopilot(f"udpin://127.0.0.1:{port}")
    try:
        mavproxy_missions(entries, ap, exe, port)
    finally:
        ap.destroy()


def mavproxy_missions(entries, ap, exe, port):
    for e in entries:
        what = os.path.basename(e["waypoints"])
        mine = wpl_items(e["waypoints"])
        proc = subprocess.Popen(
            [exe, f"--master=udpout:127.0.0.1:{port}", "--non-interactive",
             "--default-modules=wp", "--target-system=1", "--target-component=1",
             f"--cmd=wp load {e['waypoints']}"],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            cwd=os.path.dirname(e["waypoints"]))
        try:
            got = ap.wait(60.0)
        finally:
            proc.terminate()
            try:
                out, _ = proc.communicate(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                out, _ = proc.communicate()
        check(got is not None, f"{what}: MAVProxy uploaded it\n{out.decode(errors='replace')[-2000:]}")
        if got is not None:
            # MAVProxy sends home (line 0) as item 0, as ArduPilot expects.
            same_items([sdk_tuple(it) for it in got[1]], mine, f"{what}: MAVProxy upload")
        print("ok", what, len(mine), "items", flush=True)


def main():
    entries = json.load(open(sys.argv[1]))
    base = 14600 + os.getpid() % 300 * 2
    mavsdk_checks([e for e in entries if "plan" in e], base)
    mavproxy_checks([e for e in entries if "waypoints" in e], base + 1)
    print(f"checks ok: {PASSES[0]}, failed: {len(FAILURES)}")
    sys.exit(1 if FAILURES else 0)


if __name__ == "__main__":
    main()

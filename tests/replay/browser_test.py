#!/usr/bin/python3
"""Replays opened in a real browser (headless Chromium, from file://).

usage: browser_test.py CASE --highway BIN --replay BIN [--keep DIR]
CASE: scene | collision | size | compare. Each case makes its runs with the highway binary,
writes replays (highway --replay and the replay converter), loads them in Chromium and checks
what the page draws: window.replayState() (written into the DOM with ?dump=1 and read back
with --dump-dom) against trajectories.csv, console messages (there must be none), and the pixels
of a screenshot (decoded with PIL). Exits 1 naming every failed check.
"""
import argparse
import csv
import html
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import urllib.parse

from PIL import Image

WINDOW = (1400, 900)
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--force-color-profile=srgb", "--hide-scrollbars",
         "--window-size=%d,%d" % WINDOW]
# The documented colours (docs/highway.md, Replay): speed / desired speed 0.5, 1.0, 1.1.
SLOW, AT_DESIRED, FAST = (91, 42, 134), (60, 191, 74), (242, 225, 76)
RED, ORANGE, ROAD = (224, 0, 0), (255, 140, 0), (64, 68, 74)

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAILED: " + what, file=sys.stderr)
    return ok


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, **kw)
    if r.returncode != 0:
        sys.exit("command failed (%d): %s\n%s" % (r.returncode, " ".join(cmd), r.stderr))
    return r


def chromium_binary():
    path = shutil.which("chromium") or shutil.which("chromium-browser")
    if not path:
        sys.exit("chromium not found: scripts/install-deps.sh installs Debian's chromium")
    return path


def chromium(args, url):
    profile = tempfile.mkdtemp(prefix="lfmcts_chromium_")
    try:
        return subprocess.run([chromium_binary()] + FLAGS + ["--user-data-dir=" + profile] + args +
                              [url], capture_output=True, text=True, timeout=120)
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def url_of(path, query):
    return "file://" + os.path.abspath(path) + ("?" + urllib.parse.urlencode(query) if query else "")


def probe(path, queries):
    """replayState() of the page at path after each set of URL parameters in turn (one page load,
    ?probes=...); checks that the page ran, with no console message and no page error."""
    r = chromium(["--enable-logging=stderr", "--v=0", "--dump-dom"],
                 url_of(path, {"probes": json.dumps(queries)}))
    console = [l for l in r.stderr.splitlines() if ":CONSOLE" in l]
    m = re.search(r'<pre id="replay-state" hidden="">(.*?)</pre>', r.stdout, re.S)
    name = os.path.basename(path)
    check(m is not None, "%s: the page wrote no state (it did not run)" % name)
    check(not console, "%s: console messages: %s" % (name, console))
    states = json.loads(html.unescape(m.group(1))) if m else []
    check(len(states) == len(queries), "%s: %d states for %d probes" % (name, len(states),
                                                                      len(queries)))
    for st in states:
        check(st["errors"] == [], "%s %s: page errors %s" % (name, st["probe"], st["errors"]))
    return states if len(states) == len(queries) else [None] * len(queries)


def screenshot(path, query, out_png):
    r = chromium(["--screenshot=" + out_png], url_of(path, query))
    if not os.path.exists(out_png):
        sys.exit("chromium wrote no screenshot: " + r.stderr[-2000:])
    return Image.open(out_png).convert("RGB")


def near(pixel, colour, tol=2):
    return all(abs(a - b) <= tol for a, b in zip(pixel, colour))


def has_colour_near(img, x, y, colour, radius=1):
    return any(near(img.getpixel((int(x) + dx, int(y) + dy)), colour)
               for dx in range(-radius, radius + 1) for dy in range(-radius, radius + 1))


def trajectories(csv_path):
    by_step = {}
    with open(csv_path, newline="") as f:
        for row in csv.DictReader(f):
            by_step.setdefault(int(row["step"]), {})[int(row["id"])] = row
    return by_step


def compare_vehicles(where, drawn, rows, quant):
    """The drawn vehicles are the CSV's rows: same ids, values within the quantisation step."""
    check(sorted(v["id"] for v in drawn) == sorted(rows),
          "%s: drawn ids %s, trajectories.csv has %s" %
          (where, sorted(v["id"] for v in drawn), sorted(rows)))
    for v in drawn:
        row = rows.get(v["id"])
        if row is None:
            continue
        # CSV values are rounded to 4 (positions, speeds) or 2 (accelerations) decimals.
        for key, col, csv_tol in (("x_m", "x_m", 5e-5), ("y_m", "y_m", 5e-5),
                                  ("vx_mps", "vx_mps", 5e-5), ("vy_mps", "vy_mps", 5e-5),
                                  ("ax_mps2", "ax_mps2", 5e-3), ("ay_mps2", "ay_mps2", 5e-3)):
            q = quant[key.split("_")[0]]
            tol = q / 2 + csv_tol + 1e-9
            check(abs(v[key] - float(row[col])) <= tol,
                  "%s: vehicle %d %s drawn %.6f, trajectories.csv %s (tolerance %.2g)" %
                  (where, v["id"], key, v[key], row[col], tol))
        check(v["action"] == int(row["action"]),
              "%s: vehicle %d action %d, trajectories.csv %s" % (where, v["id"], v["action"],
                                                                 row["action"]))
        check(abs(v["desired_speed_mps"] - float(row["desired_speed_mps"])) <= 5e-5,
              "%s: vehicle %d desired speed" % (where, v["id"]))


def write_config(path, text):
    with open(path, "w") as f:
        f.write(text)
    return path


SCENE = """{"simulation": {"duration_s": 4, "seed": 3}, "demand": {"flow_veh_per_h": 0},
 "planner": {"kind": "mcts-nudging", "iterations": 50},
 "vehicles": [
  {"id": 1, "x_m": 60, "y_m": 2.0, "vx_mps": 30, "desired_speed_mps": 30, "controller": "constant"},
  {"id": 2, "x_m": 40, "y_m": 6.0, "vx_mps": 15, "desired_speed_mps": 30, "controller": "constant"},
  {"id": 3, "x_m": 30, "y_m": 8.5, "vx_mps": 33, "desired_speed_mps": 30, "controller": "constant"},
  {"id": 4, "x_m": 20, "y_m": 4.0, "vx_mps": 27, "desired_speed_mps": 30}]}"""

COLLISION = """{"simulation": {"duration_s": 4}, "demand": {"flow_veh_per_h": 0},
 "vehicles": [
  {"id": 1, "x_m": 100, "y_m": 5.0, "vx_mps": 20, "desired_speed_mps": 20, "controller": "constant"},
  {"id": 2, "x_m": 80, "y_m": 5.5, "vx_mps": 30, "desired_speed_mps": 30, "controller": "constant"}]}"""


def case_scene(a, work):
    cfg = write_config(os.path.join(work, "scene.json"), SCENE)
    out = os.path.join(work, "scene")
    direct = os.path.join(work, "scene-direct.html")
    converted = os.path.join(work, "scene-converted.html")
    run([a.highway, "--config", cfg, "--quiet", "--out", out, "--replay", direct])
    run([a.replay, out, "--out", converted])
    steps = trajectories(os.path.join(out, "trajectories.csv"))
    times = (0.0, 2.0, 3.75)
    for page in (direct, converted):
        name = os.path.basename(page)
        extra = [] if page == converted else [
            {"t": 1.1}, {"t": 1.1, "smooth": 0}, {"t": 2.0, "follow": 4},
            {"t": 2.0, "follow": 4, "keys": "Escape"},
            {"t": 1.0, "keys": "ArrowRight,ArrowRight,ArrowLeft,ArrowUp,ArrowUp,-"},
            {"t": 1.0, "keys": "space"}]
        states = probe(page, [{"t": t} for t in times] + extra)
        for t, s in zip(times, states):
            if not s:
                continue
            run0 = s["runs"][0]
            step = round(t / 0.25)
            check(run0["frame"]["step"] == step, "%s t=%g: frame step %s" % (name, t, run0["frame"]))
            compare_vehicles("%s t=%g" % (name, t), run0["vehicles"], steps[step],
                             run0["quantisation"])
            colours = {v["id"]: tuple(v["colour"]) for v in run0["vehicles"]}
            check(colours.get(1) == AT_DESIRED, "%s: vehicle 1 at its desired speed is %s" %
                  (name, colours.get(1)))
            check(colours.get(2) == SLOW, "%s: vehicle 2 at half its desired speed is %s" %
                  (name, colours.get(2)))
            check(colours.get(3) == FAST, "%s: vehicle 3 at 1.1 x desired is %s" %
                  (name, colours.get(3)))
        if page == direct:
            scene_interaction(direct, steps, states[len(times):])
    # Pixels: each vehicle in view has its colour at its centre; the road elsewhere is road.
    img = screenshot(direct, {"t": 2.0}, os.path.join(work, "scene.png"))
    s = probe(direct, [{"t": 2.0}])[0]
    if s:
        run0 = s["runs"][0]
        in_view = [v for v in run0["vehicles"] if v["in_view"]]
        check(len(in_view) >= 3, "t=2: %d vehicles in view, want at least 3" % len(in_view))
        for v in in_view:
            x, y, w, h = v["rect_px"]
            px = img.getpixel((int(x + w / 2), int(y + h / 2)))
            check(near(px, v["colour"]), "screenshot: vehicle %d centre pixel %s, its colour %s" %
                  (v["id"], px, v["colour"]))
        road = run0["road_px"]
        k = s["window"]["px_per_m"]
        tested = 0
        for metre in range(2, 150, 7):  # road points at least 6 m from every vehicle
            if any(abs(metre - v["x_m"]) < 6 for v in run0["vehicles"]):
                continue
            tested += 1
            px = (road["left"] + metre * k, road["top"] + 0.3 * road["height"])
            got = img.getpixel((int(px[0]), int(px[1])))
            check(near(got, ROAD), "screenshot: road at x = %d m is %s, want %s" % (metre, got, ROAD))
        check(tested >= 10, "only %d road points tested" % tested)
        # A click at vehicle 4's centre (canvas pixels) follows it.
        v4 = [v for v in run0["vehicles"] if v["id"] == 4][0]
        x, y, w, h = v4["rect_px"]
        c = s["canvas_px"]
        s2 = probe(direct, [{"t": 2.0, "click": "%f,%f" % (x + w / 2 - c["left"],
                                                           y + h / 2 - c["top"])}])[0]
        if s2:
            check(s2["follow"] == {"run": 0, "id": 4}, "a click on vehicle 4 follows %s" %
                  s2["follow"])


def scene_interaction(page, steps, states):
    smooth, step_only, follow, escape, keys, space = states
    # Between steps the positions are interpolated (smooth), or the earlier step's (smooth=0).
    if smooth and step_only:
        for v, v0 in zip(sorted(smooth["runs"][0]["vehicles"], key=lambda v: v["id"]),
                         sorted(step_only["runs"][0]["vehicles"], key=lambda v: v["id"])):
            a4, a5 = steps[4][v["id"]], steps[5][v["id"]]
            want = float(a4["x_m"]) + 0.4 * (float(a5["x_m"]) - float(a4["x_m"]))
            check(abs(v["x_m"] - want) < 0.01, "t=1.1 smooth: vehicle %d x %.4f, want %.4f" %
                  (v["id"], v["x_m"], want))
            check(abs(v0["x_m"] - float(a4["x_m"])) < 0.01,
                  "t=1.1 smooth=0: vehicle %d x %.4f, want step 4's %s" % (v0["id"], v0["x_m"],
                                                                         a4["x_m"]))
    # Following: the window is centred on the vehicle, the panel shows it; escape stops.
    if follow:
        v4 = [v for v in follow["runs"][0]["vehicles"] if v["id"] == 4][0]
        centre = (follow["window"]["x0_m"] + follow["window"]["x1_m"]) / 2
        check(follow["follow"] == {"run": 0, "id": 4}, "follow=4: state %s" % follow["follow"])
        check(abs(centre - v4["x_m"]) < 0.01, "follow=4: window centre %.2f, vehicle at %.2f" %
              (centre, v4["x_m"]))
        names = json.loads(re.search(r'"action_names":(\[.*?\])', open(page).read()).group(1))
        panel = follow["panel_text"]
        check("Vehicle 4 (followed" in panel, "follow=4: the panel shows %r" % panel)
        for text in (names[v4["action"]], "%.2f m/s" % v4["vx_mps"],
                     "%.2f m/s" % v4["desired_speed_mps"], "ax %.2f" % v4["ax_mps2"]):
            check(text in panel, "follow=4: the panel does not show %r: %r" % (text, panel))
    if escape:
        check(escape["follow"] is None, "escape stops following: %s" % escape["follow"])
    if keys:
        check(abs(keys["t"] - 1.25) < 1e-9, "keys: two steps forward and one back from 1.0 give %g"
              % keys["t"])
        check(keys["speed"] == 4, "keys: two speed-ups from 1x give %gx" % keys["speed"])
        width = keys["window"]["x1_m"] - keys["window"]["x0_m"]
        check(abs(width - 225) < 1e-6, "keys: zoom out from 150 m gives %g m" % width)
    if space:
        check(space["playing"], "keys: space does not start playing")


def case_collision(a, work):
    cfg = write_config(os.path.join(work, "collision.json"), COLLISION)
    out = os.path.join(work, "collision")
    page = os.path.join(work, "collision.html")
    run([a.highway, "--config", cfg, "--quiet", "--out", out, "--replay", page])
    summary = json.load(open(os.path.join(out, "summary.json")))
    steps = trajectories(os.path.join(out, "trajectories.csv"))
    shots = [("overlap", {"t": 2.0, "window": 40, "x": 140}, RED),
             ("gap", {"t": 1.5, "window": 40, "x": 130}, ORANGE)]
    states = probe(page, [{"t": 1.75}, {"t": 0, "keys": "n,n"}] + [q for _, q, _ in shots])
    s = states[0]
    if s:
        ev = s["events"]["list"]
        collisions = [e for e in ev if e["kind"] == "collision"]
        check(len(collisions) == summary["collisions"] == 1,
              "collision events %s, summary.json collisions %d" % (collisions,
                                                                   summary["collisions"]))
        check(any(e["time_s"] == 1.75 and {e["rear_id"], e["front_id"]} == {1, 2}
                  for e in collisions), "no collision of 1 and 2 at t = 1.75 in %s" % collisions)
        check([e["time_s"] for e in ev if e["kind"] == "gap"] == [1.5],
              "gap collisions at %s, want 1.5" % [e["time_s"] for e in ev])
        check(summary["safety"]["gap_collisions"] == 1, "summary.json gap collisions %s" %
              summary["safety"]["gap_collisions"])
        rows = s["events"]["rows"]
        check(len(rows) == 2, "the event list has %d rows, want 2" % len(rows))
        check(any("1.75" in r and "collision" in r and "gap" not in r and "2 \u2013 1" in r
                  for r in rows), "the event list has no collision of 2 and 1 at 1.75: %s" % rows)
        # Both events are beyond the entrance zone (x about 140 m): the zone column says so.
        check(all(r.endswith("road") for r in rows), "the event list's zones: %s" % rows)
        check(all(e["zone"] == "road" for e in ev), "event zones %s" % [e["zone"] for e in ev])
        compare_vehicles("collision t=1.75", s["runs"][0]["vehicles"], steps[7],
                         s["runs"][0]["quantisation"])
        check(all(v["flags"] == 2 for v in s["runs"][0]["vehicles"]),
              "at t=1.75 both vehicles are flagged overlapping: %s" %
              [v["flags"] for v in s["runs"][0]["vehicles"]])
    # The n key jumps to the next event: from t = 0 twice lands on the collision.
    if states[1]:
        check(abs(states[1]["t"] - 1.75) < 1e-9, "keys n, n from 0 land at %g, want 1.75" %
              states[1]["t"])
    # Pixels: the overlap is red, the gap bar orange.
    for (name, q, colour), s in zip(shots, states[2:]):
        img = screenshot(page, q, os.path.join(work, "collision-%s.png" % name))
        if not s:
            continue
        v = sorted(s["runs"][0]["vehicles"], key=lambda v: v["x_m"])
        (x0, y0, w0, h0), (x1, y1, w1, h1) = v[0]["rect_px"], v[1]["rect_px"]
        top, bottom = max(y0, y1), min(y0 + h0, y1 + h1)
        cx = (max(x0, x1) + min(x0 + w0, x1 + w1)) / 2 if name == "overlap" else (x0 + w0 + x1) / 2
        cy = (top + bottom) / 2
        check(has_colour_near(img, cx, cy, colour), "screenshot t=%g: the %s at (%d, %d) is %s, "
              "want %s" % (q["t"], name, cx, cy, img.getpixel((int(cx), int(cy))), colour))


def case_size(a, work):
    page = os.path.join(work, "size.html")
    run([a.highway, "--flow", "12000", "--duration", "600", "--planner", "mcts-nudging",
         "--iterations", "30", "--threads", "2", "--quiet", "--replay", page])
    size = os.path.getsize(page)
    print("600 s at 12000 veh/h: replay of %.2f MB" % (size / 1e6))
    check(size <= 25e6, "the 600 s 12000 veh/h replay is %.1f MB, over 25 MB" % (size / 1e6))
    r = chromium(["--enable-logging=stderr", "--v=0", "--dump-dom"],
                 url_of(page, {"t": 300, "bench": 600, "dump": 1}))
    console = [l for l in r.stderr.splitlines() if ":CONSOLE" in l]
    check(not console, "size.html: console messages %s" % console)
    m = re.search(r'<pre id="replay-state" hidden="">(.*?)</pre>', r.stdout, re.S)
    if not check(m is not None, "size.html: the page wrote no state"):
        return
    s = json.loads(html.unescape(m.group(1)))
    check(s["errors"] == [], "size.html: page errors %s" % s["errors"])
    run0 = s["runs"][0]
    check(run0["counts"]["frames"] == 2400, "frames %d, want 2400" % run0["counts"]["frames"])
    print("%d vehicle rows; %d vehicles drawn at the end of the benchmark" %
          (run0["counts"]["rows"], len(run0["vehicles"])))
    check(len(run0["vehicles"]) > 30, "only %d vehicles drawn" % len(run0["vehicles"]))
    b = s["bench_ms"]
    print("page ready in %.0f ms; a frame (drawn and painted, the whole road in view): median "
          "%.2f ms, p95 %.2f ms, max %.2f ms over %d frames" % (s["load_ms"], b["median"],
                                                                b["p95"], b["max"], b["frames"]))
    check(b["median"] < 1000 / 60, "median frame time %.1f ms: over a 60 fps frame" % b["median"])


def case_compare(a, work):
    scene = os.path.join(a.source, "examples", "scenarios", "fast_vehicle_behind.json")
    dirs = []
    for planner in ("mcts", "mcts-nudging"):
        d = os.path.join(work, planner)
        run([a.highway, "--config", scene, "--planner", planner, "--quiet", "--out", d])
        dirs.append(d)
    page = os.path.join(work, "compare.html")
    run([a.replay] + dirs + ["--out", page])
    s = probe(page, [{"t": 4.0}])[0]
    if not s:
        return
    check(len(s["runs"]) == 2, "two runs drawn: %d" % len(s["runs"]))
    check([r["planner"] for r in s["runs"]] == ["mcts", "mcts-nudging"],
          "planners %s" % [r["planner"] for r in s["runs"]])
    for r, d in zip(s["runs"], dirs):
        compare_vehicles("compare %s t=4" % r["planner"], r["vehicles"],
                         trajectories(os.path.join(d, "trajectories.csv"))[16], r["quantisation"])
    check(s["runs"][0]["road_px"]["top"] < s["runs"][1]["road_px"]["top"],
          "the second road is below the first")
    hit = [e for e in s["events"]["list"] if e["kind"] == "collision"]
    check(hit and all(e["run"] == 0 for e in hit),
          "collisions only in run 1 (mcts, front only): %s" % hit)
    check(any(r.startswith("run 1") or "run 1 collision" in r for r in s["events"]["rows"]),
          "the event list names the run: %s" % s["events"]["rows"])
    # The header names every entrance's demand: the on-ramp scenario's main road and ramp.
    ramp = os.path.join(a.source, "examples", "scenarios", "on_ramp.json")
    ramp_dir, ramp_page = os.path.join(work, "ramp"), os.path.join(work, "ramp.html")
    run([a.highway, "--config", ramp, "--duration", "2", "--quiet", "--out", ramp_dir,
         "--replay", ramp_page])
    dom = chromium(["--dump-dom"], url_of(ramp_page, None)).stdout
    check("flow <b>5400 veh/h + ramp 1200 veh/h</b>" in dom,
          "the on-ramp replay's header gives both entrances' flows: %s" %
          re.findall(r"flow <b>[^<]*</b>", dom))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("case", choices=["scene", "collision", "size", "compare"])
    p.add_argument("--highway", required=True)
    p.add_argument("--replay", required=True)
    p.add_argument("--source", default=os.path.join(os.path.dirname(__file__), "..", ".."))
    p.add_argument("--keep", help="keep the files here (default: a temporary directory)")
    a = p.parse_args()
    work = a.keep or tempfile.mkdtemp(prefix="lfmcts_browser_")
    os.makedirs(work, exist_ok=True)
    try:
        globals()["case_" + a.case](a, work)
    finally:
        if not a.keep:
            shutil.rmtree(work, ignore_errors=True)
    if failures:
        sys.exit("%d check(s) failed" % len(failures))
    print("%s: all checks passed" % a.case)


if __name__ == "__main__":
    main()

#pragma once
/// @file viewer.hpp
/// The replay viewer's page (docs/highway.md, section Replay): HTML, CSS and JavaScript inline,
/// no network, no library. GENERATED from assets/replay/viewer.html, viewer.css and viewer.js by
/// cmake/EmbedReplayViewer.cmake: do not edit. Edit the assets, then run
/// `cmake --build build/release --target update_replay_viewer_header` (the test
/// "replay: the committed viewer header is current" fails until then).
///
/// write_replay_html (replay.hpp) puts the run's data at viewer_data_marker. For tests and
/// scripts the page reads URL parameters (t, x, window, follow, speed, play, smooth, keys,
/// click, dump, probes, bench) and exposes window.replayState(); see viewer.js.

#include <string>
#include <string_view>

namespace lfmcts::replay {

/// The page in pieces of at most 15000 bytes (one string literal each), in order.
inline constexpr std::string_view viewer_page_pieces[] = {
    R"lfmcts_html(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>lfmcts highway replay</title>
<style>
:root { --ink: #1d2127; --muted: #5d6470; --line: #d5d8dc; --panel: #ffffff; --page: #f5f5f3; }
* { box-sizing: border-box; }
body { margin: 0; font: 13px/1.4 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif;
       color: var(--ink); background: var(--page); }
header { padding: 8px 14px 6px; border-bottom: 1px solid var(--line); background: var(--panel); }
header h1 { font-size: 15px; margin: 0 0 2px; font-weight: 600; }
.run-head { display: flex; flex-wrap: wrap; gap: 2px 14px; color: var(--muted); }
.run-head b { color: var(--ink); font-weight: 600; }
.run-head .tag { color: #fff; background: #5d6470; border-radius: 3px; padding: 0 5px; }
#controls { display: flex; flex-wrap: wrap; align-items: center; gap: 6px; padding: 6px 14px;
            background: var(--panel); border-bottom: 1px solid var(--line); }
#controls button { min-width: 30px; height: 26px; border: 1px solid #b9bec6; border-radius: 4px;
                   background: #f0f1f3; cursor: pointer; font: inherit; }
#controls button:hover { background: #e4e6ea; }
#controls select { height: 26px; font: inherit; }
#slider { flex: 1 1 240px; min-width: 160px; }
#clock { font-variant-numeric: tabular-nums; min-width: 210px; }
#controls label { color: var(--muted); user-select: none; }
#stage { position: relative; }
#view { display: block; width: 100%; cursor: grab; }
#view.dragging { cursor: grabbing; }
#panels { display: grid; grid-template-columns: minmax(260px, 1fr) minmax(300px, 1.2fr)
          minmax(300px, 1.2fr); gap: 10px; padding: 8px 14px 14px; }
.panel { background: var(--panel); border: 1px solid var(--line); border-radius: 6px;
         padding: 8px 10px; min-width: 0; }
.panel h2 { font-size: 13px; margin: 0 0 6px; font-weight: 600; }
#legend-bar { height: 14px; border-radius: 3px; border: 1px solid #999; }
#legend-ticks { position: relative; height: 16px; color: var(--muted); font-size: 11px; }
#legend-ticks span { position: absolute; transform: translateX(-50%); }
.swatch { display: inline-block; width: 22px; height: 11px; vertical-align: -1px;
          margin-right: 5px; border-radius: 2px; }
.keys { color: var(--muted); font-size: 12px; margin-top: 6px; }
.keys kbd { border: 1px solid #c4c8ce; border-bottom-width: 2px; border-radius: 3px;
            padding: 0 3px; font: 11px ui-monospace, monospace; background: #fafafa; }
#events-wrap { max-height: 260px; overflow: auto; }
#events { width: 100%; border-collapse: collapse; font-variant-numeric: tabular-nums; }
#events td, #events th { padding: 1px 6px; text-align: left; white-space: nowrap; }
#events th { position: sticky; top: 0; background: var(--panel); color: var(--muted);
             font-weight: 500; }
#events tr.ev { cursor: pointer; }
#events tr.ev:hover { background: #eef3fb; }
#events tr.ev.current { background: #dde8f8; }
.k-collision { color: #c00000; font-weight: 600; }
.k-gap { color: #d06800; font-weight: 600; }
#info dl { display: grid; grid-template-columns: auto 1fr; gap: 0 10px; margin: 0; }
#info dt { color: var(--muted); }
#info dd { margin: 0; font-variant-numeric: tabular-nums; }
#chart { width: 100%; height: 150px; display: block; margin-top: 6px; }
.muted { color: var(--muted); }
</style>
</head>
<body>
<header><h1 id="title">highway replay</h1><div id="heads"></div></header>
<div id="controls">
  <button id="b-start" title="to the start (Home)">&#x2759;&#x25C0;&#x25C0;</button>
  <button id="b-back" title="one step back (&#x2190;)">&#x25C0;&#x2759;</button>
  <button id="b-play" title="play / pause (space)">&#x25B6;</button>
  <button id="b-fwd" title="one step forward (&#x2192;)">&#x2759;&#x25B6;</button>
  <button id="b-end" title="to the end (End)">&#x25B6;&#x25B6;&#x2759;</button>
  <select id="speed" title="playback speed (&#x2191; &#x2193;)">
    <option value="0.25">0.25x</option><option value="0.5">0.5x</option>
    <option value="1" selected>1x</option><option value="2">2x</option>
    <option value="4">4x</option><option value="8">8x</option><option value="16">16x</option>
  </select>
  <input id="slider" type="range" min="0" max="1000" step="1" value="0" title="time">
  <span id="clock"></span>
  <button id="b-zoom-out" title="zoom out (-)">&minus;</button>
  <button id="b-zoom-in" title="zoom in (+)">+</button>
  <button id="b-fit" title="the whole road (0)">fit</button>
  <span id="window-label" class="muted"></span>
  <label><input id="smooth" type="checkbox" checked> smooth</label>
  <label><input id="labels" type="checkbox" checked> ids</label>
</div>
<div id="stage"><canvas id="view"></canvas></div>
<div id="panels">
  <div class="panel">
    <h2>Legend</h2>
    <div>speed / desired speed</div>
    <div id="legend-bar"></div>
    <div id="legend-ticks"></div>
    <div><span class="swatch" style="border:3px solid #e00000"></span>overlap (collision)</div>
    <div><span class="swatch" id="gap-swatch" style="border:3px solid #ff8c00"></span><span
      id="gap-legend">gap collision</span></div>
    <div><span class="swatch" style="border:2px solid #ffffff;background:#40444a;box-shadow:0 0 0 1px #40444a"></span>followed
      vehicle and its trajectory</div>
    <div class="keys"><kbd>space</kbd> play/pause &nbsp;<kbd>&#x2190;</kbd><kbd>&#x2192;</kbd> step
      (<kbd>shift</kbd> 10) &nbsp;<kbd>&#x2191;</kbd><kbd>&#x2193;</kbd> speed &nbsp;<kbd>+</kbd><kbd>-</kbd>
      zoom &nbsp;<kbd>0</kbd> fit &nbsp;<kbd>n</kbd><kbd>p</kbd> next/previous event
      &nbsp;<kbd>esc</kbd> stop following. Click a vehicle to follow it, drag to pan, wheel to
      zoom, click the strip to move there.</div>
  </div>
  <div class="panel">
    <h2 id="events-title">Events</h2>
    <div><label><input id="f-collision" type="checkbox" checked> collisions</label>
      <label><input id="f-gap" type="checkbox" checked> gap collisions</label></div>
    <div id="events-wrap"><table id="events"><thead><tr><th>t (s)</th><th>event</th>
      <th>vehicles</th><th>gap (m)</th><th>x (m)</th><th>zone</th></tr></thead><tbody></tbody></table></div>
    <div id="events-note" class="muted"></div>
  </div>
  <div class="panel" id="info"><h2>Vehicle</h2><div class="muted">Click a vehicle to follow
    it.</div></div>
</div>
<pre id="replay-state" hidden></pre>
<script type="application/json" id="lfmcts-replay-data">/*@LFMCTS_REPLAY_DATA@*/</script>
<script>
"use strict";
(function () {
  const START = performance.now(), errors = [];
  window.addEventListener("error", (e) => errors.push(String(e.message || e)));

  // ------------------------------------------------------------------ colours
  const ROAD = [64, 68, 74], PAGE = [245, 245, 243];
  const RED = "#e00000", ORANGE = "#ff8c00";
  // speed / desired speed -> colour, linear between the stops, clamped at both ends.
  const STOPS = [[0.5, [91, 42, 134]], [0.75, [59, 111, 214]], [0.9, [47, 181, 200]],
                 [1.0, [60, 191, 74]], [1.1, [242, 225, 76]]];
  function speedColour(ratio) {
    if (!(ratio > STOPS[0][0])) return STOPS[0][1];
    for (let i = 1; i < STOPS.length; i++) {
      if (ratio <= STOPS[i][0]) {
        const [r0, c0] = STOPS[i - 1], [r1, c1] = STOPS[i];
        const f = (ratio - r0) / (r1 - r0);
        return [0, 1, 2].map((k) => Math.round(c0[k] + f * (c1[k] - c0[k])));
      }
    }
    return STOPS[STOPS.length - 1][1];
  }
  const css = (c) => "rgb(" + c[0] + "," + c[1] + "," + c[2] + ")";

  // ------------------------------------------------------------------ data
  const dataElement = document.getElementById("lfmcts-replay-data");
  const DATA = JSON.parse(dataElement.textContent);
  dataElement.textContent = "";  // the decoded arrays below replace it
  const ACTIONS = DATA.action_names || [];
  function bytes(b64) {
    const s = atob(b64), n = s.length, u = new Uint8Array(n);
    for (let i = 0; i < n; i++) u[i] = s.charCodeAt(i);
    return u;
  }
  const u8 = (s) => bytes(s), i8 = (s) => new Int8Array(bytes(s).buffer);
  const u32 = (s) => new Uint32Array(bytes(s).buffer), f64 = (s) => new Float64Array(bytes(s).buffer);
  function channel(c) {
    const q = new Uint16Array(bytes(c.u16).buffer), out = new Float64Array(q.length);
    for (let i = 0; i < q.length; i++) out[i] = c.min + q[i] * c.scale;
    return out;
  }
  function num(v, digits) { return v === null || v === undefined ? "n/a" : Number(v).toFixed(digits); }

  function decodeRun(r, index) {
    const s = r.summary, cfg = s.config;
    const run = {
      index, summary: s, cfg, every: r.every, gap: r.gap_threshold_m,
      L: cfg.road.length_m, T: cfg.simulation.time_step_s,
      steps: u32(r.frames.step_u32), times: f64(r.frames.time_f64), starts: u32(r.frames.start_u32),
      vid: u32(r.vehicles.id_u32), vdes: f64(r.vehicles.desired_f64),
      vlen: f64(r.vehicles.length_f64), vwid: f64(r.vehicles.width_f64),
      vconst: u8(r.vehicles.constant_u8),
      rv: u32(r.rows.vehicle_u32), x: channel(r.rows.x), y: channel(r.rows.y),
      vx: channel(r.rows.vx), vy: channel(r.rows.vy), ax: channel(r.rows.ax), ay: channel(r.rows.ay),
      action: i8(r.rows.action_i8), flags: u8(r.rows.flags_u8), counts: r.counts,
      quant: { x: r.rows.x.scale, y: r.rows.y.scale, vx: r.rows.vx.scale, vy: r.rows.vy.scale,
               ax: r.rows.ax.scale, ay: r.rows.ay.scale },
      events: r.events.map((e) => Object.assign({ run: index }, e)),
    };
    // The road's cross-section: [0, width_m], or with a profile its boundaries' extent
    // [Y0, Y0 + W] (the drawing's height) and the profile's points.
    run.profile = Array.isArray(cfg.road.profile) ? cfg.road.profile : null;
    run.Y0 = run.profile ? Math.min(...run.profile.map((p) => p.right_m)) : 0;
    run.W = run.profile ? Math.max(...run.profile.map((p) => p.left_m)) - run.Y0 : cfg.road.width_m;
    const nf = run.steps.length, nr = run.rv.length, nv = run.vid.length;
    run.nf = nf; run.nr = nr;
    run.end = (f) => (f + 1 < nf ? run.starts[f + 1] : nr);
    // The same vehicle's row in the next frame (-1 if none), the frame of each row.
    run.next = new Int32Array(nr).fill(-1);
    run.rowFrame = new Uint32Array(nr);
    const last = new Int32Array(nv).fill(-1), count = new Uint32Array(nv);
    for (let f = 0; f < nf; f++) {
      for (let i = run.starts[f], e = run.end(f); i < e; i++) {
        const v = run.rv[i];
        run.rowFrame[i] = f;
        if (last[v] >= 0 && run.rowFrame[last[v]] === f - 1) run.next[last[v]] = i;
        last[v] = i;
        count[v]++;
      }
    }
    // Each vehicle's rows in frame order (its trajectory).
    run.vStart = new Uint32Array(nv + 1);
    for (let v = 0; v < nv; v++) run.vStart[v + 1] = run.vStart[v] + count[v];
    run.vRows = new Uint32Array(nr);
    const fill = run.vStart.slice(0, nv);
    for (let i = 0; i < nr; i++) run.vRows[fill[run.rv[i]]++] = i;
    run.byId = new Map();
    for (let v = 0; v < nv; v++) run.byId.set(run.vid[v], v);
    return run;
  }
  const RUNS = DATA.runs.map(decodeRun);
  for (const r of DATA.runs) r.frames = r.vehicles = r.rows = null;  // free the base64 text
  const T0 = Math.min(...RUNS.map((r) => (r.nf ? r.times[0] : 0)));
  const T1 = Math.max(...RUNS.map((r) => (r.nf ? r.times[r.nf - 1] : 0)));
  const EVENTS = [].concat(...RUNS.map((r) => r.events)).sort((a, b) => a.time_s - b.time_s || a.run - b.run);

  // ------------------------------------------------------------------ state
  // The view's state from parameters: get(name) is the value given, or null.
  const params = new URLSearchParams(location.search);
  const maxL = Math.max(...RUNS.map((r) => r.L));
  function freshState(get) {
    const pnum = (k, d) => (get(k) !== null && isFinite(parseFloat(get(k))) ? parseFloat(get(k)) : d);
    const s = {
      t: Math.min(Math.max(pnum("t", T0), T0), T1), playing: get("play") === "1",
      speed: pnum("speed", 1), windowM: Math.min(Math.max(pnum("window", Math.min(150, maxL)), 10), maxL * 1.2),
      centre: 0, follow: null, smooth: get("smooth") !== "0", labels: true, dirty: true,
      currentEvent: -1, drawMs: [],
    };
    s.centre = pnum("x", s.windowM / 2);
    if (get("follow") !== null) {
      const f = get("follow").split(":");
      const run = f.length > 1 ? parseInt(f[0], 10) : 0, id = parseInt(f[f.length - 1], 10);
      if (RUNS[run] && RUNS[run].byId.has(id)) s.follow = { run, id };
    }
    return s;
  }
  const S = freshState((k) => params.get(k));

  // Frame at or before t (-1 before the first).
  function frameAt(run, t) {
    let lo = 0, hi = run.nf - 1, f = -1;
    while (lo <= hi) {
      const m = (lo + hi) >> 1;
      if (run.times[m] <= t + 1e-9) { f = m; lo = m + 1; } else hi = m - 1;
    }
    return f;
  }
  // The vehicles drawn at time t: frame f, positions interpolated towards frame f + 1.
  function drawn(run, t) {
    const f = frameAt(run, t), out = [];
    if (f < 0) return { f, list: out };
    let a = 0;
    if (S.smooth && f + 1 < run.nf) a = Math.min(Math.max((t - run.times[f]) / (run.times[f + 1] - run.times[f]), 0), 1);
    for (let i = run.starts[f], e = run.end(f); i < e; i++) {
      const v = run.rv[i], n = run.next[i];
      let x = run.x[i], y = run.y[i];
      if (a > 0 && n >= 0) { x += a * (run.x[n] - x); y += a * (run.y[n] - y); }
      out.push({ row: i, v, x, y });
    }
    return { f, list: out };
  }

  // ------------------------------------------------------------------ layout
  const canvas = document.getElementById("view"), ctx = canvas.getContext("2d");
  const L = { width: 0, height: 0, k: 1, x0: 0, runs: [] };
  const PAD = 12, AXIS = 16, LABEL = 16, GAP = 10;
  function layout() {
    const w = canvas.parentElement.clientWidth;
    L.width = w;
    L.k = (w - 2 * PAD) / S.windowM;
    let y = 6;
    L.runs = RUNS.map((run) => {
      const r = { label: y };
      y += RUNS.length > 1 ? LABEL : 0;
      r.axis = y; y += AXIS;
      r.road = y; r.roadH = run.W * L.k; y += r.roadH + 8;
      r.ovK = (w - 2 * PAD) / maxL;
      r.ov = y; r.ovH = Math.max(run.W * r.ovK, 6); y += r.ovH + GAP;
      return r;
    });
    L.height = Math.ceil(y);
    const dpr = window.devicePixelRatio || 1;
    canvas.width = Math.round(w * dpr); canvas.height = Math.round(L.height * dpr);
    canvas.style.height = L.height + "px";
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    S.dirty = true;
  }

  function clampCentre() {
    const half = S.windowM / 2, lo = Math.min(half - 20, maxL / 2), hi = Math.max(maxL - half + 20, maxL / 2);
    S.centre = Math.min(Math.max(S.centre, lo), hi);
  }
  function followed() {
    if (!S.follow) return null;
    const run = RUNS[S.follow.run], d = drawn(run, S.t);
    const item = d.list.find((it) => run.vid[it.v] === S.follow.id);
    return item ? { run, item, f: d.f } : null;
  }

  // ------------------------------------------------------------------ drawing
  function niceStep(k) {
)lfmcts_html",
    R"lfmcts_html(    for (const s of [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000]) if (s * k >= 70) return s;
    return 2000;
  }
  // The road with a profile as a closed path: the right boundary forwards, the left one back,
  // each point's value held from x = 0 to the first point and from the last to the road's end.
  function roadShape(run, X, Y) {
    const p = run.profile;
    const xs = [0, ...p.map((q) => q.x_m), run.L].map((x) => Math.min(Math.max(x, 0), run.L));
    const at = (x, key) => {
      if (x <= p[0].x_m) return p[0][key];
      for (let i = 1; i < p.length; i++)
        if (x <= p[i].x_m)
          return p[i - 1][key] + (x - p[i - 1].x_m) / (p[i].x_m - p[i - 1].x_m) * (p[i][key] - p[i - 1][key]);
      return p[p.length - 1][key];
    };
    ctx.beginPath();
    xs.forEach((x, i) => (i ? ctx.lineTo(X(x), Y(at(x, "right_m"))) : ctx.moveTo(X(x), Y(at(x, "right_m")))));
    for (let i = xs.length - 1; i >= 0; i--) ctx.lineTo(X(xs[i]), Y(at(xs[i], "left_m")));
    ctx.closePath();
  }
  // Entrances besides the main one: a mark across their cross-section at x, and the x by which
  // their vehicles must have merged, dashed.
  function entranceMarks(run, X, Y) {
    const es = Array.isArray(run.cfg.entrances) ? run.cfg.entrances : [];
    ctx.save();
    ctx.strokeStyle = "#ffd400"; ctx.lineWidth = 2;
    ctx.fillStyle = "#1d2127"; ctx.font = "11px system-ui, sans-serif"; ctx.textBaseline = "bottom";
    for (const e of es) {
      const lo = e.y_range_m ? e.y_range_m[0] : run.Y0, hi = e.y_range_m ? e.y_range_m[1] : run.Y0 + run.W;
      ctx.beginPath(); ctx.moveTo(X(e.x_m), Y(lo)); ctx.lineTo(X(e.x_m), Y(hi)); ctx.stroke();
      ctx.fillText(e.name, X(e.x_m) + 3, Y(lo) - 2);
      if (e.merge_by_m !== null && e.merge_by_m !== undefined) {
        ctx.setLineDash([4, 3]);
        ctx.beginPath(); ctx.moveTo(X(e.merge_by_m), Y(lo)); ctx.lineTo(X(e.merge_by_m), Y(hi)); ctx.stroke();
        ctx.setLineDash([]);
      }
    }
    ctx.restore();
  }

  function draw() {
    const t0 = performance.now();
    const fol = followed();
    if (fol) S.centre = fol.item.x;
    clampCentre();
    L.x0 = S.centre - S.windowM / 2;
    const k = L.k, X = (x) => PAD + (x - L.x0) * k;
    ctx.fillStyle = css(PAGE);
    ctx.fillRect(0, 0, L.width, L.height);
    const states = [];
    RUNS.forEach((run, ri) => {
      const lay = L.runs[ri], d = drawn(run, S.t);
      const Y = (y) => lay.road + (run.W + run.Y0 - y) * k;
      states.push({ run, lay, d });
      if (RUNS.length > 1) {
        ctx.fillStyle = "#1d2127"; ctx.font = "600 12px system-ui, sans-serif"; ctx.textBaseline = "top";
        ctx.fillText(runName(run), PAD, lay.label + 1);
      }
      // Axis.
      const step = niceStep(k);
      ctx.fillStyle = "#5d6470"; ctx.strokeStyle = "#9aa0a8"; ctx.lineWidth = 1;
      ctx.font = "11px system-ui, sans-serif"; ctx.textBaseline = "top"; ctx.textAlign = "center";
      for (let m = Math.ceil(Math.max(L.x0, 0) / step) * step; m <= Math.min(L.x0 + S.windowM, run.L); m += step) {
        const px = Math.round(X(m)) + 0.5;
        ctx.beginPath(); ctx.moveTo(px, lay.axis + 11); ctx.lineTo(px, lay.road); ctx.stroke();
        ctx.fillText(m + " m", px, lay.axis - 1);
      }
      ctx.textAlign = "left";
      // Road.
      ctx.save();
      ctx.beginPath(); ctx.rect(PAD, lay.road - 4, L.width - 2 * PAD, lay.roadH + 8); ctx.clip();
      const rx0 = X(0), rx1 = X(run.L);
      if (run.profile) {
        roadShape(run, X, Y);
        ctx.fillStyle = css(ROAD); ctx.fill();
        ctx.strokeStyle = "rgba(255,255,255,0.85)"; ctx.lineWidth = 1.5; ctx.stroke();
      } else {
        ctx.fillStyle = css(ROAD);
        ctx.fillRect(rx0, lay.road, rx1 - rx0, lay.roadH);
        ctx.fillStyle = "rgba(255,255,255,0.85)";
        ctx.fillRect(rx0, lay.road, rx1 - rx0, 1.5);
        ctx.fillRect(rx0, lay.road + lay.roadH - 1.5, rx1 - rx0, 1.5);
      }
      entranceMarks(run, X, Y);
      // Trajectory of the followed vehicle so far.
      if (fol && fol.run === run) trail(run, fol, X, Y);
      drawVehicles(run, d.list, X, Y, k, true, fol && fol.run === run ? fol.item : null, lay);
      ctx.restore();
      // Overview strip: the whole road, the window, every vehicle.
      const ok = lay.ovK, OX = (x) => PAD + x * ok, OY = (y) => lay.ov + (run.W + run.Y0 - y) * ok;
      ctx.fillStyle = css(ROAD);
      if (run.profile) { roadShape(run, OX, OY); ctx.fill(); }
      else ctx.fillRect(OX(0), lay.ov, run.L * ok, lay.ovH);
      drawVehicles(run, d.list, OX, OY, ok, false, null, null);
      ctx.strokeStyle = "#ffd400"; ctx.lineWidth = 2;
      ctx.strokeRect(OX(Math.max(L.x0, 0)), lay.ov - 2, Math.min(S.windowM, run.L) * ok, lay.ovH + 4);
    });
    S.lastStates = states;
    S.dirty = false;
    S.drawMs.push(performance.now() - t0);
    if (S.drawMs.length > 240) S.drawMs.shift();
    updateClock();
    updateInfo(fol);
  }

  function drawVehicles(run, list, X, Y, k, main, fol, lay) {
    const flagged = [];
    for (const it of list) {
      const v = it.v, l = run.vlen[v], w = run.vwid[v];
      const px = X(it.x - l / 2), py = Y(it.y + w / 2), pw = l * k, ph = w * k;
      if (main && (px > L.width || px + pw < 0)) continue;
      const colour = speedColour(run.vx[it.row] / run.vdes[v]);
      ctx.fillStyle = css(colour);
      ctx.fillRect(px, py, Math.max(pw, 1), Math.max(ph, 1));
      if (main) {
        ctx.strokeStyle = "rgba(0,0,0,0.5)"; ctx.lineWidth = 1;
        ctx.strokeRect(px + 0.5, py + 0.5, pw - 1, ph - 1);
      }
      const fl = run.flags[it.row];
      if (fl) flagged.push({ it, px, py, pw, ph, l, w, fl });
      if (main && S.labels && k >= 7) {
        ctx.fillStyle = "rgba(255,255,255,0.9)"; ctx.font = "10px system-ui, sans-serif";
        ctx.textBaseline = "bottom";
        ctx.fillText(String(run.vid[v]), px, py - 1);
      }
      if (fol && fol === it) {
        ctx.strokeStyle = "#ffffff"; ctx.lineWidth = 2;
        ctx.strokeRect(px - 3, py - 3, pw + 6, ph + 6);
      }
    }
    // Gap collisions: orange outline and a bar across the gap; overlaps: red outline and the
    // overlapping area filled red.
    const lw = main ? 3 : 1.5;
    for (let i = 0; i < flagged.length; i++) {
      const a = flagged[i];
      ctx.strokeStyle = a.fl & 2 ? RED : ORANGE; ctx.lineWidth = lw;
      ctx.strokeRect(a.px - lw / 2, a.py - lw / 2, a.pw + lw, a.ph + lw);
      for (let j = i + 1; j < flagged.length; j++) {
        const b = flagged[j];
        const dx = Math.abs(b.it.x - a.it.x), dy = Math.abs(b.it.y - a.it.y);
        const hl = (a.l + b.l) / 2, hw = (a.w + b.w) / 2;
        if (!(dy < hw)) continue;
        const y0 = Math.max(a.py, b.py), y1 = Math.min(a.py + a.ph, b.py + b.ph);
        if (dx < hl) {
          ctx.fillStyle = RED;
          const x0 = Math.max(a.px, b.px), x1 = Math.min(a.px + a.pw, b.px + b.pw);
          ctx.fillRect(x0, y0, x1 - x0, y1 - y0);
        } else if (dx - hl < run.gap && main) {
          const [r, f] = a.it.x < b.it.x ? [a, b] : [b, a];
          ctx.fillStyle = ORANGE;
          ctx.fillRect(r.px + r.pw, (y0 + y1) / 2 - 1.5, f.px - r.px - r.pw, 3);
        }
      }
    }
  }

  function trail(run, fol, X, Y) {
    const v = fol.item.v;
    ctx.beginPath();
    let started = false;
    for (let j = run.vStart[v]; j < run.vStart[v + 1]; j++) {
      const i = run.vRows[j];
      if (run.rowFrame[i] > fol.f) break;
      const px = X(run.x[i]), py = Y(run.y[i]);
      if (!started) { ctx.moveTo(px, py); started = true; } else ctx.lineTo(px, py);
    }
    ctx.lineTo(X(fol.item.x), Y(fol.item.y));
    ctx.strokeStyle = "rgba(0,0,0,0.6)"; ctx.lineWidth = 4; ctx.stroke();
    ctx.strokeStyle = "#ffffff"; ctx.lineWidth = 2; ctx.stroke();
  }

  // ------------------------------------------------------------------ panels
  // The demand of every entrance: the main one's flow, then each further entrance's by name.
  function flows(c) {
    const es = Array.isArray(c.entrances) ? c.entrances : [];
    return c.demand.flow_veh_per_h + " veh/h" + es.map((e) =>
      " + " + esc(e.name) + " " + (e.demand ? e.demand.flow_veh_per_h : "?") + " veh/h").join("");
  }
  function runName(run) {
    const c = run.cfg;
    return (RUNS.length > 1 ? "run " + (run.index + 1) + ": " : "") + run.summary.planner + ", " +
      c.planner.iterations + " iterations, " + flows(c) + ", seed " + c.simulation.seed;
  }
  function header() {
    const d = RUNS[0].cfg.description;
    document.getElementById("title").textContent =
      (RUNS.length > 1 ? "Two highway runs" : "Highway run") + (d ? ": " + d : "");
    document.title = "lfmcts replay: " + RUNS.map((r) => r.summary.planner).join(" vs ");
    const heads = document.getElementById("heads");
    RUNS.forEach((run) => {
      const s = run.summary, c = run.cfg, div = document.createElement("div");
      const safety = s.safety || {};
      // The replay's own count, when it differs from summary.json's (see docs/highway.md).
      const found = (summary, replay) => (summary === replay ? "" : " (replay: " + replay + ")");
      div.className = "run-head";
      const item = (k, v) => "<span>" + k + " <b>" + v + "</b></span>";
      div.innerHTML = (RUNS.length > 1 ? "<span class=tag>run " + (run.index + 1) + "</span>" : "") +
        item("planner", esc(s.planner)) + item("iterations", c.planner.iterations) +
        item("flow", flows(c)) + item("seed", c.simulation.seed) +
        item("simulated", num(s.simulated_time_s, 0) + " s") +
        item("collisions", s.collisions + found(s.collisions, run.counts.collisions)) +
        item("gap collisions (&lt; " + run.gap + " m)", safety.gap_collisions === undefined
          ? run.counts.gap_collisions + " (found in the replay)"
          : safety.gap_collisions + found(safety.gap_collisions, run.counts.gap_collisions)) +
        (safety.ttc_events === undefined ? "" : item("TTC events", safety.ttc_events)) +
        (safety.min_gap_m === undefined ? "" : item("min gap", num(safety.min_gap_m, 2) + " m")) +
        item("boundary events", s.boundary_events) +
        item("mean speed", num(s.mean_speed_mps, 2) + " m/s") +
        item("mean delay", num(s.mean_delay_s, 2) + " s") +
        item("vehicles", s.vehicles_entered + " entered, " + s.vehicles_exited + " exited") +
        item("replay", (run.every > 1 ? "every " + run.every + "th step, " : "every step, ") + run.nf + " frames");
      heads.appendChild(div);
    });
    const g = RUNS[0].gap;
    document.getElementById("gap-legend").textContent =
      "gap collision: side by side overlap, bumper gap < " + g + " m";
    const bar = document.getElementById("legend-bar"), ticks = document.getElementById("legend-ticks");
    const lo = 0.4, hi = 1.2, pos = (r) => ((r - lo) / (hi - lo)) * 100;
    const stops = [[lo, STOPS[0][1]]].concat(STOPS, [[hi, STOPS[STOPS.length - 1][1]]]);
    bar.style.background = "linear-gradient(to right," +
      stops.map(([r, c]) => css(c) + " " + pos(r).toFixed(1) + "%").join(",") + ")";
    ticks.innerHTML = STOPS.map(([r]) => "<span style='left:" + pos(r) + "%'>" +
      (r === 0.5 ? "&le;0.5" : r === 1.1 ? "&ge;1.1" : r) + "</span>").join("");
  }
  function esc(s) { return String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c]); }

  const MAX_LISTED = 1000;
  let listed = [];
  function fillEvents() {
    const show = { collision: document.getElementById("f-collision").checked,
                   gap: document.getElementById("f-gap").checked };
    const body = document.querySelector("#events tbody");
    body.textContent = "";
    listed = EVENTS.filter((e) => show[e.kind]);
    const frag = document.createDocumentFragment();
    listed.slice(0, MAX_LISTED).forEach((e, i) => {
      const tr = document.createElement("tr");
      tr.className = "ev"; tr.dataset.i = i;
      tr.innerHTML = "<td>" + e.time_s.toFixed(2) + "</td><td class='k-" + e.kind + "'>" +
        (RUNS.length > 1 ? "run " + (e.run + 1) + " " : "") + (e.kind === "collision" ? "collision" : "gap collision") +
        "</td><td>" + e.rear_id + " &ndash; " + e.front_id + "</td><td>" + e.gap_m.toFixed(2) +
        "</td><td>" + e.x_m.toFixed(1) + "</td><td>" + (e.zone || "") + "</td>";
      tr.addEventListener("click", () => jumpToEvent(listed.indexOf(e)));
      frag.appendChild(tr);
    });
    body.appendChild(frag);
    const nc = EVENTS.filter((e) => e.kind === "collision").length, ng = EVENTS.length - nc;
    document.getElementById("events-title").textContent =
      "Events: " + nc + " collision" + (nc === 1 ? "" : "s") + ", " + ng + " gap collision" + (ng === 1 ? "" : "s") +
      (EVENTS.some((e) => e.zone) ? ", " + EVENTS.filter((e) => e.zone === "entrance").length + " in the entrance zone" : "");
    document.getElementById("events-note").textContent = listed.length > MAX_LISTED
      ? "the first " + MAX_LISTED + " of " + listed.length + " are listed; n and p step through all"
      : listed.length === 0 ? "none" : "";
  }
  function jumpToEvent(i) {
    if (i < 0 || i >= listed.length) return;
    const e = listed[i];
    S.playing = false; S.follow = null; S.t = e.time_s; S.centre = e.x_m; S.currentEvent = i;
    document.querySelectorAll("#events tr.current").forEach((tr) => tr.classList.remove("current"));
    const tr = document.querySelector("#events tr[data-i='" + i + "']");
    if (tr) { tr.classList.add("current"); tr.scrollIntoView({ block: "nearest" }); }
    S.dirty = true;
  }
  function nextEvent(dir) {
    if (!listed.length) return;
    let i;
    if (dir > 0) { i = listed.findIndex((e) => e.time_s > S.t + 1e-6); if (i < 0) return; }
    else { i = -1; for (let j = 0; j < listed.length; j++) if (listed[j].time_s < S.t - 1e-6) i = j; if (i < 0) return; }
    jumpToEvent(i);
  }

  const info = document.getElementById("info");
  let infoKey = "";
  function updateInfo(fol) {
    if (!S.follow) {
      if (infoKey !== "none") { info.innerHTML = "<h2>Vehicle</h2><div class=muted>Click a vehicle to follow it.</div>"; infoKey = "none"; }
      return;
    }
    const run = RUNS[S.follow.run];
    if (!fol) {
      info.innerHTML = "<h2>Vehicle " + S.follow.id + "</h2><div class=muted>not on the road at t = " + S.t.toFixed(2) + " s</div>";
      infoKey = "";
      return;
    }
    const i = fol.item.row, v = fol.item.v, a = run.action[i];
    const rows = [
      ["run", runName(run)], ["controller", run.vconst[v] ? "constant" : "planner"],
      ["position", "x " + fol.item.x.toFixed(2) + " m, y " + fol.item.y.toFixed(2) + " m"],
      ["speed", run.vx[i].toFixed(2) + " m/s (vy " + run.vy[i].toFixed(2) + ")"],
      ["desired speed", run.vdes[v].toFixed(2) + " m/s (" + (100 * run.vx[i] / run.vdes[v]).toFixed(0) + " %)"],
      ["acceleration", "ax " + run.ax[i].toFixed(2) + ", ay " + run.ay[i].toFixed(2) + " m/s\u00b2"],
      ["action", a < 0 ? "none" : a + " " + (ACTIONS[a] || "")],
      ["size", run.vlen[v] + " x " + run.vwid[v] + " m"],
)lfmcts_html",
    R"lfmcts_html(      ["state", run.flags[i] & 2 ? "<span class=k-collision>overlapping</span>" : run.flags[i] & 1 ? "<span class=k-gap>gap collision</span>" : "clear"],
    ];
    info.innerHTML = "<h2>Vehicle " + S.follow.id + " (followed; esc to stop)</h2><dl>" +
      rows.map(([k, val]) => "<dt>" + k + "</dt><dd>" + val + "</dd>").join("") +
      "</dl><canvas id=chart></canvas>";
    infoKey = "";
    chart(run, v, fol.f);
  }
  // The followed vehicle's speed (with its desired speed) and lateral position so far.
  function chart(run, v, f) {
    const c = document.getElementById("chart"), dpr = window.devicePixelRatio || 1;
    const w = c.clientWidth, h = c.clientHeight;
    c.width = w * dpr; c.height = h * dpr;
    const g = c.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    const rows = [];
    for (let j = run.vStart[v]; j < run.vStart[v + 1]; j++) {
      const i = run.vRows[j];
      if (run.rowFrame[i] > f) break;
      rows.push(i);
    }
    if (!rows.length) return;
    const ta = run.times[run.rowFrame[rows[0]]], tb = Math.max(run.times[f], ta + run.T);
    let vmax = run.vdes[v];
    for (const i of rows) vmax = Math.max(vmax, run.vx[i]);
    vmax = Math.ceil(vmax / 5) * 5;
    const half = h / 2, left = 34;
    const tx = (t) => left + ((t - ta) / (tb - ta)) * (w - left - 4);
    const panel = (top, lo, hi, label, value, colour, ref) => {
      const py = (val) => top + half - 14 - ((val - lo) / (hi - lo)) * (half - 22);
      g.fillStyle = "#5d6470"; g.font = "10px system-ui, sans-serif"; g.textBaseline = "middle";
      g.fillText(hi + "", 2, py(hi)); g.fillText(lo + "", 2, py(lo));
      g.fillText(label, left + 4, top + 6);
      g.strokeStyle = "#d5d8dc"; g.lineWidth = 1; g.strokeRect(left, py(hi), w - left - 4, py(lo) - py(hi));
      if (ref !== undefined) {
        g.setLineDash([4, 3]); g.strokeStyle = "#3cbf4a"; g.beginPath();
        g.moveTo(left, py(ref)); g.lineTo(w - 4, py(ref)); g.stroke(); g.setLineDash([]);
      }
      g.strokeStyle = colour; g.lineWidth = 1.5; g.beginPath();
      rows.forEach((i, n) => { const X = tx(run.times[run.rowFrame[i]]), Y = py(value(i)); n ? g.lineTo(X, Y) : g.moveTo(X, Y); });
      g.stroke();
    };
    panel(0, 0, vmax, "vx (m/s), desired dashed", (i) => run.vx[i], "#2a62c9", run.vdes[v]);
    panel(half, run.Y0, run.Y0 + run.W, "y (m)", (i) => run.y[i], "#8a3ab9");
  }

  // ------------------------------------------------------------------ clock and controls
  const slider = document.getElementById("slider"), clock = document.getElementById("clock");
  slider.max = String(Math.max(1, Math.round((T1 - T0) * 100)));
  function updateClock() {
    slider.value = String(Math.round((S.t - T0) * 100));
    const run = RUNS[0], f = frameAt(run, S.t);
    clock.textContent = "t = " + S.t.toFixed(2) + " / " + T1.toFixed(2) + " s" + (f >= 0 ? "  (step " + run.steps[f] + ")" : "");
    document.getElementById("b-play").innerHTML = S.playing ? "&#x2759;&#x2759;" : "&#x25B6;";
    document.getElementById("window-label").textContent = "window " + Math.round(S.windowM) + " m";
  }
  function frameTimes(dir) {
    let best = dir > 0 ? Infinity : -Infinity;
    for (const run of RUNS) {
      const f = frameAt(run, S.t);
      if (dir > 0) { const n = f + 1; if (n < run.nf) best = Math.min(best, run.times[n]); }
      else {
        let p = f; if (p >= 0 && run.times[p] >= S.t - 1e-9) p--;
        if (p >= 0) best = Math.max(best, run.times[p]);
      }
    }
    return best;
  }
  function stepFrames(dir, n) {
    S.playing = false;
    for (let i = 0; i < n; i++) { const t = frameTimes(dir); if (!isFinite(t)) break; S.t = t; }
    S.dirty = true;
  }
  function setT(t) { S.t = Math.min(Math.max(t, T0), T1); S.dirty = true; }
  function zoom(factor, anchorPx) {
    const before = anchorPx === undefined ? S.centre : L.x0 + (anchorPx - PAD) / L.k;
    S.windowM = Math.min(Math.max(S.windowM * factor, 10), maxL * 1.2);
    layout();
    if (anchorPx !== undefined && !S.follow) S.centre = before - (anchorPx - PAD) / L.k + S.windowM / 2;
    S.dirty = true;
  }
  const speeds = [0.25, 0.5, 1, 2, 4, 8, 16];
  const speedSel = document.getElementById("speed");
  function setSpeed(v) { S.speed = v; speedSel.value = String(v); }
  function syncControls() {
    if (!speeds.includes(S.speed)) S.speed = 1;
    speedSel.value = String(S.speed);
    document.getElementById("smooth").checked = S.smooth;
  }
  syncControls();
  speedSel.addEventListener("change", () => { S.speed = parseFloat(speedSel.value); speedSel.blur(); });
  const on = (id, f) => document.getElementById(id).addEventListener("click", (e) => { f(); e.currentTarget.blur(); });
  function togglePlay() { if (!S.playing && S.t >= T1) S.t = T0; S.playing = !S.playing; S.dirty = true; }
  on("b-play", togglePlay);
  on("b-back", () => stepFrames(-1, 1));
  on("b-fwd", () => stepFrames(1, 1));
  on("b-start", () => { S.playing = false; setT(T0); });
  on("b-end", () => { S.playing = false; setT(T1); });
  on("b-zoom-in", () => zoom(1 / 1.5));
  on("b-zoom-out", () => zoom(1.5));
  on("b-fit", () => { S.windowM = maxL; S.centre = maxL / 2; S.follow = null; layout(); });
  slider.addEventListener("input", () => { S.playing = false; setT(T0 + parseInt(slider.value, 10) / 100); });
  document.getElementById("smooth").addEventListener("change", (e) => { S.smooth = e.target.checked; S.dirty = true; });
  document.getElementById("labels").addEventListener("change", (e) => { S.labels = e.target.checked; S.dirty = true; });
  document.getElementById("f-collision").addEventListener("change", fillEvents);
  document.getElementById("f-gap").addEventListener("change", fillEvents);
  document.addEventListener("keydown", (e) => {
    if (e.target && (e.target.tagName === "INPUT" && e.target.type !== "checkbox" && e.target.type !== "range")) return;
    const handled = {
      " ": togglePlay, ArrowLeft: () => stepFrames(-1, e.shiftKey ? 10 : 1),
      ArrowRight: () => stepFrames(1, e.shiftKey ? 10 : 1),
      ArrowUp: () => setSpeed(speeds[Math.min(speeds.indexOf(S.speed) + 1, speeds.length - 1)]),
      ArrowDown: () => setSpeed(speeds[Math.max(speeds.indexOf(S.speed) - 1, 0)]),
      "+": () => zoom(1 / 1.5), "=": () => zoom(1 / 1.5), "-": () => zoom(1.5),
      "0": () => document.getElementById("b-fit").click(), Home: () => { S.playing = false; setT(T0); },
      End: () => { S.playing = false; setT(T1); }, n: () => nextEvent(1), p: () => nextEvent(-1),
      Escape: () => { S.follow = null; S.dirty = true; },
    }[e.key];
    if (handled) { e.preventDefault(); handled(); }
  });

  // Mouse: drag pans, a click selects the vehicle under it, the wheel zooms, the strip moves.
  let drag = null;
  function hit(px, py) {
    for (const st of S.lastStates || []) {
      const lay = st.lay, run = st.run;
      if (py >= lay.ov - 3 && py <= lay.ov + lay.ovH + 3) return { strip: true, x: (px - PAD) / lay.ovK };
      if (py < lay.road - 6 || py > lay.road + lay.roadH + 6) continue;
      let best = null, bestD = Infinity;
      for (const it of st.d.list) {
        const l = run.vlen[it.v], w = run.vwid[it.v];
        const cx = PAD + (it.x - L.x0) * L.k, cy = lay.road + (run.W + run.Y0 - it.y) * L.k;
        const hx = Math.max(l * L.k / 2, 4) + 2, hy = Math.max(w * L.k / 2, 4) + 2;
        const d = Math.abs(px - cx) / hx + Math.abs(py - cy) / hy;
        if (Math.abs(px - cx) <= hx && Math.abs(py - cy) <= hy && d < bestD) { best = it; bestD = d; }
      }
      return { road: true, run, item: best };
    }
    return null;
  }
  canvas.addEventListener("mousedown", (e) => {
    const r = canvas.getBoundingClientRect();
    drag = { x: e.clientX, y: e.clientY, centre: S.centre, moved: false, px: e.clientX - r.left, py: e.clientY - r.top };
    const h = hit(drag.px, drag.py);
    drag.strip = h && h.strip;
    if (drag.strip) { S.follow = null; S.centre = h.x; S.dirty = true; }
  });
  window.addEventListener("mousemove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x;
    if (Math.abs(dx) > 3 || Math.abs(e.clientY - drag.y) > 3) drag.moved = true;
    if (!drag.moved) return;
    canvas.classList.add("dragging");
    if (drag.strip) {
      const r = canvas.getBoundingClientRect(), h = hit(e.clientX - r.left, drag.py);
      if (h && h.strip) S.centre = h.x;
    } else { S.follow = null; S.centre = drag.centre - dx / L.k; }
    S.dirty = true;
  });
  window.addEventListener("mouseup", () => {
    if (drag && !drag.moved && !drag.strip) {
      const h = hit(drag.px, drag.py);
      if (h && h.road) S.follow = h.item ? { run: h.run.index, id: h.run.vid[h.item.v] } : null;
      S.dirty = true;
    }
    drag = null; canvas.classList.remove("dragging");
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    const r = canvas.getBoundingClientRect();
    zoom(e.deltaY > 0 ? 1.15 : 1 / 1.15, e.clientX - r.left);
  }, { passive: false });
  window.addEventListener("resize", layout);

  // ------------------------------------------------------------------ loop
  let lastNow = null;
  function tick(now) {
    if (S.playing) {
      if (lastNow !== null) S.t += Math.min(now - lastNow, 100) / 1000 * S.speed;
      if (S.t >= T1) { S.t = T1; S.playing = false; }
      S.dirty = true;
    }
    lastNow = now;
    if (S.dirty) draw();
    requestAnimationFrame(tick);
  }

  // ------------------------------------------------------------------ state for tests
  window.replayState = function () {
    const cr = canvas.getBoundingClientRect();
    const ox = cr.left + window.scrollX, oy = cr.top + window.scrollY;
    const sorted = S.drawMs.slice().sort((a, b) => a - b);
    return {
      t: S.t, playing: S.playing, speed: S.speed, smooth: S.smooth,
      window: { x0_m: L.x0, x1_m: L.x0 + S.windowM, px_per_m: L.k },
      follow: S.follow, errors: errors.slice(), canvas_px: { left: ox, top: oy },
      colours: { road: ROAD, page: PAGE },
      draw_ms: { frames: sorted.length, median: sorted.length ? sorted[sorted.length >> 1] : null,
                 max: sorted.length ? sorted[sorted.length - 1] : null },
      load_ms: loadMs, bench_ms: benchSummary,
      events: { total: EVENTS.length, listed: listed.length,
                rows: Array.from(document.querySelectorAll("#events tbody tr")).slice(0, 50).map((tr) => tr.textContent),
                list: EVENTS.slice(0, 200) },
      panel_text: info.textContent,
      runs: (S.lastStates || []).map((st) => {
        const run = st.run, lay = st.lay, d = st.d;
        return {
          planner: run.summary.planner, frame: d.f >= 0 ? { index: d.f, step: run.steps[d.f], time_s: run.times[d.f] } : null,
          road_px: { left: ox + PAD + (0 - L.x0) * L.k, top: oy + lay.road, height: lay.roadH },
          strip_px: { left: ox + PAD, top: oy + lay.ov, height: lay.ovH, px_per_m: lay.ovK },
          quantisation: run.quant, counts: run.counts,
          vehicles: d.list.map((it) => {
            const v = it.v, i = it.row, l = run.vlen[v], w = run.vwid[v];
            const rx = PAD + (it.x - l / 2 - L.x0) * L.k, ry = lay.road + (run.W + run.Y0 - it.y - w / 2) * L.k;
            return { id: run.vid[v], x_m: it.x, y_m: it.y, vx_mps: run.vx[i], vy_mps: run.vy[i],
                     ax_mps2: run.ax[i], ay_mps2: run.ay[i], action: run.action[i],
                     desired_speed_mps: run.vdes[v], length_m: l, width_m: w,
                     controller: run.vconst[v] ? "constant" : "planner", flags: run.flags[i],
                     colour: speedColour(run.vx[i] / run.vdes[v]),
                     in_view: rx + l * L.k >= 0 && rx <= L.width,
                     rect_px: [ox + rx, oy + ry, l * L.k, w * L.k] };
          }),
        };
      }),
    };
  };

  header();
  fillEvents();
  layout();
  draw();
  const loadMs = performance.now() - START;
  // bench=N: N frames, each 1/60 s of wall time at 16x, the whole road in view; copying the
  // canvas into a 1 x 1 one makes it paint at once, so each time includes the painting.
  let benchSummary = null;
  if (params.has("bench")) {
    const n = Math.max(1, parseInt(params.get("bench"), 10) || 600), ms = [], t = S.t;
    const sink = document.createElement("canvas").getContext("2d");
    S.windowM = maxL; S.centre = maxL / 2; layout();
    for (let i = 0; i < n; i++) {
      S.t = T0 + ((t - T0 + i * 16 / 60) % Math.max(T1 - T0, 1e-9));
      const t0 = performance.now();
      draw();
      sink.drawImage(canvas, 0, 0, 1, 1);
      ms.push(performance.now() - t0);
    }
    ms.sort((a, b) => a - b);
    benchSummary = { frames: n, median: ms[n >> 1], p95: ms[Math.floor(n * 0.95)], max: ms[n - 1] };
  }
  // Scripted input through the real handlers: keys=space,ArrowRight,... and click=X,Y (canvas
  // CSS pixels), in that order.
  function scriptedInput(get) {
    if (get("keys") !== null)
      for (const k of get("keys").split(","))
        document.dispatchEvent(new KeyboardEvent("keydown", { key: k === "space" ? " " : k, bubbles: true }));
    if (get("click") !== null) {
      const [cx, cy] = get("click").split(",").map(parseFloat), r = canvas.getBoundingClientRect();
      const at = { clientX: r.left + cx, clientY: r.top + cy, bubbles: true };
      canvas.dispatchEvent(new MouseEvent("mousedown", at));
      window.dispatchEvent(new MouseEvent("mouseup", at));
    }
    if (S.dirty) draw();
  }
  scriptedInput((k) => params.get(k));
  const out = document.getElementById("replay-state");
  if (params.get("dump") === "1") out.textContent = JSON.stringify(window.replayState());
  // probes=[{t: 2, follow: 4, keys: "n"}, ...]: each from a fresh state, the states as a list.
  if (params.has("probes")) {
    const states = [];
    for (const p of JSON.parse(params.get("probes"))) {
      const get = (k) => (p[k] === undefined || p[k] === null ? null : String(p[k]));
      Object.assign(S, freshState(get));
      syncControls();
      layout();
      draw();
      scriptedInput(get);
      states.push(Object.assign({ probe: p }, window.replayState()));
    }
    out.textContent = JSON.stringify(states);
  }
  requestAnimationFrame(tick);
})();
</script>
</body>
</html>
)lfmcts_html",
};

/// Where the data JSON goes in the page.
inline constexpr std::string_view viewer_data_marker = "/*@LFMCTS_REPLAY_DATA@*/";

/// The page: the pieces joined (once, on first use).
inline const std::string& viewer_page() {
  static const std::string page = [] {
    std::string s;
    for (const std::string_view piece : viewer_page_pieces) s += piece;
    return s;
  }();
  return page;
}

}  // namespace lfmcts::replay

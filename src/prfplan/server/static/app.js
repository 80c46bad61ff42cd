// prfplan playground: the page's whole script (vanilla JS, no build step, no CDN).
// The server computes everything (/api/plan, /api/simulate, /api/vprf, /api/map);
// this script edits the scenario (the YAML schema as JSON) and draws the answers.
"use strict";

const $ = (id) => document.getElementById(id);
const COLORS = {
  cellOccupied: "#374151", cellUnknown: "#d1d5db", grid: "#e5e7eb", node: "#cbd5e1",
  obstacle: "#475569", grown: "rgba(249, 115, 22, 0.22)", hidden: "#7c3aed",
  lattice: "#94a3b8", curve: "#2563eb", pieceA: "#0ea5e9", pieceB: "#f59e0b",
  fault: "#dc2626", ranked: "rgba(16, 185, 129, 0.55)", start: "#16a34a", goal: "#dc2626",
  trace: "#7c3aed", plan: "#10b981", robot: "#111827", cone: "rgba(250, 204, 21, 0.28)",
  detected: "#f97316", replan: "#db2777",
};

const state = {
  examples: [], scenario: null, files: null, map: null,
  plan: null, vprf: null, sim: null, t: 0, playing: false, lastFrame: 0,
  tool: "start", drag: null, poly: [], layers: {}, busy: false,
};

// ------------------------------------------------------------------ status and helpers
function setStatus(text, kind) {
  const el = $("status");
  el.textContent = text;
  el.className = "status" + (kind ? " " + kind : "");
}

function round3(v) { return Math.round(v * 1000) / 1000; }

function fmt(v, unit) {
  if (v === null || v === undefined) return "–";
  if (typeof v === "number") {
    if (!isFinite(v)) return "inf";
    const a = Math.abs(v);
    const s = a >= 1e7 ? v.toExponential(3) : a >= 1000 ? v.toFixed(0) : Number(v.toPrecision(4)).toString();
    return unit ? s + " " + unit : s;
  }
  if (typeof v === "boolean") return v ? "yes" : "no";
  return String(v);
}

async function api(path, body) {
  const options = body === undefined ? {} : {
    method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body),
  };
  const response = await fetch(path, options);
  const type = response.headers.get("Content-Type") || "";
  const data = type.includes("json") ? await response.json() : await response.text();
  if (!response.ok) {
    const message = data && data.error ? data.error : "HTTP " + response.status;
    throw new Error(message);
  }
  return data;
}

function requestBody() {
  const scenario = JSON.parse(JSON.stringify(state.scenario));
  return state.files ? { scenario, files: state.files } : scenario;
}

function planQuery(extra) {
  const q = new URLSearchParams();
  for (const key of ["objective", "moves", "curve", "legs"]) q.set(key, $(key).value);
  for (const [k, v] of Object.entries(extra || {})) q.set(k, v);
  return q.toString();
}

// ------------------------------------------------------------------ the world box
function gridInfo() {
  if (state.map) {
    const m = state.map;
    return { origin: m.origin, cell: m.resolution, m: m.width - 1, n: m.height - 1 };
  }
  const g = state.scenario.grid;
  const origin = g.origin || [0, 0];
  return { origin, cell: g.cell, m: Math.round(g.size[0] / g.cell), n: Math.round(g.size[1] / g.cell) };
}

function worldBox() {
  const g = gridInfo();
  const half = state.map ? g.cell / 2 : 0;
  return {
    x0: g.origin[0] - half, y0: g.origin[1] - half,
    x1: g.origin[0] + g.m * g.cell + half, y1: g.origin[1] + g.n * g.cell + half,
  };
}

const view = { s: 1, ox: 0, oy: 0, box: null, w: 0, h: 0 };

function fitView() {
  const canvas = $("canvas");
  const rect = canvas.getBoundingClientRect();
  const dpr = window.devicePixelRatio || 1;
  canvas.width = Math.max(1, Math.round(rect.width * dpr));
  canvas.height = Math.max(1, Math.round(rect.height * dpr));
  view.w = rect.width; view.h = rect.height;
  if (!state.scenario) return;
  const box = worldBox();
  const pad = 28;
  const s = Math.min((rect.width - 2 * pad) / (box.x1 - box.x0), (rect.height - 2 * pad) / (box.y1 - box.y0));
  view.s = s; view.box = box;
  view.ox = (rect.width - s * (box.x1 - box.x0)) / 2;
  view.oy = (rect.height - s * (box.y1 - box.y0)) / 2;
}

function px(p) { return [view.ox + (p[0] - view.box.x0) * view.s, view.oy + (view.box.y1 - p[1]) * view.s]; }
function world(x, y) { return [view.box.x0 + (x - view.ox) / view.s, view.box.y1 - (y - view.oy) / view.s]; }

function snap(p) {
  const g = gridInfo();
  const i = Math.min(g.m, Math.max(0, Math.round((p[0] - g.origin[0]) / g.cell)));
  const j = Math.min(g.n, Math.max(0, Math.round((p[1] - g.origin[1]) / g.cell)));
  return [round3(g.origin[0] + i * g.cell), round3(g.origin[1] + j * g.cell)];
}

function clearance() {
  const r = state.scenario.robot || {};
  return (r.radius === undefined ? 0.15 : r.radius) + (r.margin === undefined ? 0.05 : r.margin);
}

// ------------------------------------------------------------------ drawing
function shapePath(ctx, o) {
  ctx.beginPath();
  if (o.type === "circle") {
    const c = px(o.center);
    ctx.arc(c[0], c[1], o.radius * view.s, 0, 2 * Math.PI);
  } else if (o.type === "rectangle") {
    const a = px(o.min), b = px(o.max);
    ctx.rect(a[0], b[1], b[0] - a[0], a[1] - b[1]);
  } else {
    o.points.forEach((p, k) => { const q = px(p); if (k) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]); });
    ctx.closePath();
  }
}

function polyline(ctx, points, color, width, dash) {
  if (!points || points.length < 2) return;
  ctx.beginPath();
  points.forEach((p, k) => { const q = px(p); if (k) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]); });
  ctx.strokeStyle = color; ctx.lineWidth = width; ctx.setLineDash(dash || []);
  ctx.lineJoin = "round"; ctx.lineCap = "round";
  ctx.stroke(); ctx.setLineDash([]);
}

function dot(ctx, p, r, color, stroke) {
  const q = px(p);
  ctx.beginPath(); ctx.arc(q[0], q[1], r, 0, 2 * Math.PI);
  ctx.fillStyle = color; ctx.fill();
  if (stroke) { ctx.strokeStyle = stroke; ctx.lineWidth = 1.5; ctx.stroke(); }
}

function drawMap(ctx) {
  const m = state.map;
  if (!m.image) {
    const off = document.createElement("canvas");
    off.width = m.width; off.height = m.height;
    const octx = off.getContext("2d");
    const img = octx.createImageData(m.width, m.height);
    for (let j = 0; j < m.height; j++) {
      for (let i = 0; i < m.width; i++) {
        const v = m.cells[j * m.width + i];
        const k = ((m.height - 1 - j) * m.width + i) * 4;  // row 0 is the lowest row
        const c = v === 1 ? [55, 65, 81] : v === 2 ? [209, 213, 219] : [255, 255, 255];
        img.data[k] = c[0]; img.data[k + 1] = c[1]; img.data[k + 2] = c[2]; img.data[k + 3] = 255;
      }
    }
    octx.putImageData(img, 0, 0);
    m.image = off;
  }
  const a = px([view.box.x0, view.box.y1]);
  ctx.imageSmoothingEnabled = false;
  ctx.drawImage(m.image, a[0], a[1], (view.box.x1 - view.box.x0) * view.s, (view.box.y1 - view.box.y0) * view.s);
}

function drawGrid(ctx) {
  const g = gridInfo();
  const step = g.cell * view.s;
  const a = px([view.box.x0, view.box.y1]);
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(a[0], a[1], (view.box.x1 - view.box.x0) * view.s, (view.box.y1 - view.box.y0) * view.s);
  if (state.map) drawMap(ctx);
  if (!state.layers.grid || step < (state.map ? 10 : 5)) return;
  ctx.strokeStyle = COLORS.grid; ctx.lineWidth = 1;
  ctx.beginPath();
  for (let i = 0; i <= g.m; i++) {
    const p = px([g.origin[0] + i * g.cell, g.origin[1]]), q = px([g.origin[0] + i * g.cell, g.origin[1] + g.n * g.cell]);
    ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]);
  }
  for (let j = 0; j <= g.n; j++) {
    const p = px([g.origin[0], g.origin[1] + j * g.cell]), q = px([g.origin[0] + g.m * g.cell, g.origin[1] + j * g.cell]);
    ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]);
  }
  ctx.stroke();
  if (step >= 16 && (g.m + 1) * (g.n + 1) < 20000) {
    for (let i = 0; i <= g.m; i++) for (let j = 0; j <= g.n; j++) {
      dot(ctx, [g.origin[0] + i * g.cell, g.origin[1] + j * g.cell], 1.6, COLORS.node);
    }
  }
}

function obstacleTimes(k, o) {
  let appear = o.appear_at === undefined || o.appear_at === null ? null : o.appear_at;
  let vanish = o.vanish_at === undefined || o.vanish_at === null ? null : o.vanish_at;
  let detected = null;
  if (state.sim) {
    for (const e of state.sim.events) {
      if (e.obstacle !== k) continue;
      if (e.kind === "appeared") appear = e.t;
      if (e.kind === "vanished") vanish = e.t;
      if (e.kind === "detected" && detected === null) detected = e.t;
    }
  }
  return { appear, vanish, detected };
}

function drawObstacles(ctx) {
  const obstacles = state.scenario.obstacles || [];
  const c = clearance();
  const t = state.sim ? state.t : null;
  obstacles.forEach((o, k) => {
    const times = obstacleTimes(k, o);
    const timed = times.appear !== null || times.vanish !== null;
    const active = t === null || ((times.appear === null || t >= times.appear) && (times.vanish === null || t < times.vanish));
    const known = !o.hidden || (t !== null && times.detected !== null && t >= times.detected);
    ctx.globalAlpha = active ? 1 : 0.25;
    if (state.layers.grown && c > 0 && known) {
      shapePath(ctx, o);
      ctx.fillStyle = COLORS.grown; ctx.strokeStyle = COLORS.grown;
      ctx.lineWidth = 2 * c * view.s; ctx.lineJoin = "round";
      ctx.fill(); ctx.stroke();
    }
    shapePath(ctx, o);
    if (o.hidden && !known) {
      ctx.setLineDash([5, 4]); ctx.strokeStyle = COLORS.hidden; ctx.lineWidth = 1.8; ctx.stroke();
      ctx.setLineDash([]);
    } else {
      ctx.fillStyle = o.hidden ? COLORS.hidden : COLORS.obstacle; ctx.fill();
    }
    if (timed) {
      ctx.setLineDash([2, 3]); ctx.strokeStyle = "#0f172a"; ctx.lineWidth = 1.2; ctx.stroke(); ctx.setLineDash([]);
    }
    ctx.globalAlpha = 1;
  });
}

function drawPlan(ctx) {
  const v = state.vprf;
  if (v && state.layers.faults) {
    const r = Math.max(2.5, Math.min(6, gridInfo().cell * view.s * 0.18));
    ctx.strokeStyle = COLORS.fault; ctx.lineWidth = 1.6;
    for (const p of v.faults) {
      const q = px(p);
      ctx.beginPath();
      ctx.moveTo(q[0] - r, q[1] - r); ctx.lineTo(q[0] + r, q[1] + r);
      ctx.moveTo(q[0] + r, q[1] - r); ctx.lineTo(q[0] - r, q[1] + r);
      ctx.stroke();
    }
  }
  if (v && state.layers.ranked) v.paths.slice(1).forEach((p) => polyline(ctx, p, COLORS.ranked, 2, [6, 4]));
  const plan = state.plan;
  if (!plan) return;
  if (state.layers.lattice && plan.nodes.length) {
    polyline(ctx, plan.nodes, COLORS.lattice, 2);
    if (plan.nodes.length < 400) plan.nodes.forEach((p) => dot(ctx, p, 2.5, COLORS.lattice));
  }
  if (state.layers.pieces && plan.pieces) {
    plan.pieces.forEach((control, k) => {
      const color = k % 2 ? COLORS.pieceB : COLORS.pieceA;
      if (control.length <= 60) {
        polyline(ctx, control, color, 1, [3, 3]);
        control.forEach((p) => { const q = px(p); ctx.fillStyle = color; ctx.fillRect(q[0] - 2, q[1] - 2, 4, 4); });
      }
    });
  }
  if (state.layers.curve) polyline(ctx, plan.curve, COLORS.curve, 3.2);
  if (state.layers.pieces && plan.pieces) {
    plan.pieces.forEach((control, k) => {
      if (k) dot(ctx, control[0], 4, "#ffffff", k % 2 ? COLORS.pieceB : COLORS.pieceA);
    });
  }
}

function poseAt(t) {
  const tr = state.sim.trajectory;
  const n = tr.t.length;
  let lo = 0, hi = n - 1;
  if (t <= tr.t[0]) return [tr.x[0], tr.y[0], tr.theta[0], 0];
  if (t >= tr.t[hi]) return [tr.x[hi], tr.y[hi], tr.theta[hi], hi];
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (tr.t[mid] <= t) lo = mid; else hi = mid; }
  const f = (t - tr.t[lo]) / (tr.t[hi] - tr.t[lo]);
  return [tr.x[lo] + f * (tr.x[hi] - tr.x[lo]), tr.y[lo] + f * (tr.y[hi] - tr.y[lo]), tr.theta[lo], lo];
}

function drawSimulation(ctx) {
  const sim = state.sim;
  if (!sim || !sim.trajectory.t.length) return;
  const t = state.t;
  let active = null;
  for (const p of sim.plans || []) if (p.t <= t) active = p;
  if (active) polyline(ctx, active.path, COLORS.plan, 2, [7, 5]);
  const pose = poseAt(t);
  const tr = sim.trajectory;
  const trace = [];
  for (let k = 0; k <= pose[3]; k++) trace.push([tr.x[k], tr.y[k]]);
  trace.push([pose[0], pose[1]]);
  polyline(ctx, trace, COLORS.trace, 2.4);
  for (const e of sim.events) {
    if (e.t > t || e.x === undefined) continue;
    if (e.kind === "detected") dot(ctx, [e.x, e.y], 5, COLORS.detected, "#ffffff");
    if (e.kind === "replan") {
      const q = px([e.x, e.y]);
      ctx.save(); ctx.translate(q[0], q[1]); ctx.rotate(Math.PI / 4);
      ctx.fillStyle = COLORS.replan; ctx.fillRect(-4.5, -4.5, 9, 9); ctx.restore();
    }
  }
  const robot = state.scenario.robot || {};
  const cam = robot.camera || {};
  const q = px([pose[0], pose[1]]);
  if (state.layers.camera) {
    ctx.save();
    const lo = px([view.box.x0, view.box.y1]);
    ctx.beginPath(); ctx.rect(lo[0], lo[1], (view.box.x1 - view.box.x0) * view.s, (view.box.y1 - view.box.y0) * view.s);
    ctx.clip();
    const fov = ((cam.fov_deg === undefined ? 60 : cam.fov_deg) * Math.PI) / 180;
    const range = (cam.range === undefined ? 2 : cam.range) * view.s;
    ctx.beginPath(); ctx.moveTo(q[0], q[1]);
    ctx.arc(q[0], q[1], range, -pose[2] - fov / 2, -pose[2] + fov / 2);
    ctx.closePath(); ctx.fillStyle = COLORS.cone; ctx.fill();
    ctx.restore();
  }
  const r = Math.max(4, (robot.radius === undefined ? 0.15 : robot.radius) * view.s);
  ctx.beginPath(); ctx.arc(q[0], q[1], r, 0, 2 * Math.PI);
  ctx.fillStyle = "rgba(17, 24, 39, 0.85)"; ctx.fill();
  ctx.beginPath(); ctx.moveTo(q[0], q[1]);
  ctx.lineTo(q[0] + Math.cos(pose[2]) * r * 1.6, q[1] - Math.sin(pose[2]) * r * 1.6);
  ctx.strokeStyle = "#facc15"; ctx.lineWidth = 2.2; ctx.stroke();
}

function routePoints() {
  const s = state.scenario;
  if (s.mission) return s.mission.waypoints.map((p, k) => ({ p, kind: k ? "goal" : "start" }));
  const out = [];
  if (s.start) out.push({ p: s.start, kind: "start" });
  if (s.goal) out.push({ p: s.goal, kind: "goal" });
  return out;
}

function drawRoute(ctx) {
  const c = clearance();
  for (const { p, kind } of routePoints()) {
    const q = px(p);
    if (c > 0) {
      ctx.beginPath(); ctx.arc(q[0], q[1], c * view.s, 0, 2 * Math.PI);
      ctx.strokeStyle = kind === "start" ? COLORS.start : COLORS.goal; ctx.lineWidth = 1;
      ctx.setLineDash([3, 2]); ctx.stroke(); ctx.setLineDash([]);
    }
    dot(ctx, p, 6, kind === "start" ? COLORS.start : COLORS.goal, "#ffffff");
    ctx.fillStyle = "#111827"; ctx.font = "600 11px system-ui, sans-serif";
    const right = q[0] + 40 > view.w;
    ctx.textAlign = right ? "right" : "left";
    ctx.fillText(kind, q[0] + (right ? -9 : 9), q[1] + (q[1] < 20 ? 16 : -8));
    ctx.textAlign = "left";
  }
}

function drawPreview(ctx) {
  const d = state.drag;
  ctx.strokeStyle = COLORS.curve; ctx.lineWidth = 1.5; ctx.setLineDash([4, 3]);
  if (d && d.kind === "circle") {
    shapePath(ctx, { type: "circle", center: d.from, radius: d.radius || 0 }); ctx.stroke();
  } else if (d && d.kind === "rectangle" && d.to) {
    const lo = [Math.min(d.from[0], d.to[0]), Math.min(d.from[1], d.to[1])];
    const hi = [Math.max(d.from[0], d.to[0]), Math.max(d.from[1], d.to[1])];
    shapePath(ctx, { type: "rectangle", min: lo, max: hi }); ctx.stroke();
  }
  ctx.setLineDash([]);
  if (state.poly.length) {
    polyline(ctx, state.poly.concat(state.hover ? [state.hover] : []), COLORS.curve, 1.5, [4, 3]);
    state.poly.forEach((p) => dot(ctx, p, 3, COLORS.curve));
  }
}

function draw() {
  const canvas = $("canvas");
  const ctx = canvas.getContext("2d");
  const dpr = window.devicePixelRatio || 1;
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, view.w, view.h);
  if (!state.scenario || !view.box) return;
  drawGrid(ctx);
  drawObstacles(ctx);
  drawPlan(ctx);
  drawSimulation(ctx);
  drawRoute(ctx);
  drawPreview(ctx);
}

// ------------------------------------------------------------------ panels
function metricsRows(doc, rows) {
  const m = doc.metrics || {};
  return rows.filter(([, key]) => key in m || key === "status").map(([label, key, unit]) => {
    const value = key === "status" ? doc.status : m[key];
    return [label, key === "status" ? value : fmt(value, unit), key];
  });
}

function showMetrics() {
  const el = $("metrics");
  const rows = [];
  if (state.plan) {
    rows.push(["plan", null]);
    for (const [label, value, key] of metricsRows(state.plan, [
      ["status", "status"], ["curve length", "curve_length", "m"], ["vertices", "vertices"],
      ["pieces", "pieces"], ["legs", "legs"], ["engine index", "index"],
      ["feasible paths", "feasible_paths"], ["min clearance", "min_clearance", "m"],
      ["required clearance", "required_clearance", "m"], ["max curvature", "max_curvature", "1/m"],
      ["method", "method"], ["plan time", "plan_seconds", "s"],
    ])) rows.push([label, value, key]);
  }
  if (state.sim) {
    rows.push(["run", null]);
    for (const [label, value, key] of metricsRows(state.sim, [
      ["status", "status"], ["time", "time", "s"], ["distance", "distance", "m"],
      ["replans", "replans"], ["detections", "detections"], ["collisions", "collisions"],
      ["min clearance", "min_clearance", "m"], ["real-time factor", "real_time_factor", "x"],
    ])) rows.push([label, value, key]);
  }
  if (!rows.length) { el.textContent = "no plan yet"; return; }
  const table = document.createElement("table");
  for (const [label, value, key] of rows) {
    const tr = table.insertRow();
    if (value === null) {
      const td = tr.insertCell(); td.colSpan = 2; td.innerHTML = "<b>" + label + "</b>";
      continue;
    }
    tr.insertCell().textContent = label;
    const td = tr.insertCell();
    td.textContent = value;
    if (key === "status") td.className = value === "ok" || value === "reached" ? "st-ok" : "st-bad";
  }
  el.replaceChildren(table);
}

function showError(message) {
  const el = $("metrics");
  const p = document.createElement("p");
  p.className = "error"; p.textContent = message;
  el.replaceChildren(p);
}

function showEvents() {
  const list = $("events");
  if (!state.sim) return;
  const items = state.sim.events.map((e) => {
    const li = document.createElement("li");
    const extra = e.kind === "replan" ? " (" + (e.reason || "") + ")" :
      e.obstacle !== undefined ? " obstacle " + e.obstacle : e.index !== undefined ? " " + e.index : "";
    li.textContent = e.t.toFixed(2) + " s  " + e.kind + extra;
    li.className = e.t <= state.t ? "past" : "future";
    li.addEventListener("click", () => { seek(e.t); });
    return li;
  });
  if (!items.length) items.push(Object.assign(document.createElement("li"), { textContent: "no events", className: "muted" }));
  list.replaceChildren(...items);
}

function showVprf() {
  const el = $("vprf");
  const v = state.vprf;
  el.className = "vprf";
  if (!v) { el.className = "vprf muted"; el.textContent = "small grids show their sorted optimum-paths vector here"; return; }
  const parts = [];
  const note = document.createElement("p"); note.className = "muted"; note.textContent = v.note || "";
  parts.push(note);
  if (v.vprf) {
    const table = document.createElement("table");
    table.createCaption().textContent = "sorted optimum-paths vector (best first)";
    const head = table.insertRow();
    for (const h of ["rank", "index", "vertices", "engine"]) { const th = document.createElement("th"); th.textContent = h; head.appendChild(th); }
    v.vprf.sorted.slice(0, 8).forEach((s, k) => {
      const tr = table.insertRow();
      for (const x of [k + 1, s.index, s.vertices, "[" + s.engine.join(" ") + "]"]) tr.insertCell().textContent = x;
    });
    parts.push(table);
    const pages = document.createElement("div"); pages.className = "pages";
    v.vprf.pages.slice(0, 6).forEach((page, k) => {
      const t = document.createElement("table");
      t.createCaption().textContent = "V(:,:," + (k + 1) + ")";
      for (const row of page) {
        const tr = t.insertRow();
        for (const x of row) { const td = tr.insertCell(); td.textContent = x === null ? "X" : x; if (x === null) td.className = "x"; }
      }
      pages.appendChild(t);
    });
    if (v.vprf.pages.length > 6) pages.appendChild(Object.assign(document.createElement("span"), { className: "muted", textContent: "+" + (v.vprf.pages.length - 6) + " pages" }));
    parts.push(pages);
  }
  el.replaceChildren(...parts);
}

function setDownloads() {
  for (const b of document.querySelectorAll("[data-download]")) {
    const which = b.dataset.download;
    const doc = which === "plan" ? state.plan : state.sim;
    const ok = doc && (b.dataset.format === "json" || which === "simulation" || doc.status === "ok");
    b.disabled = !ok || state.busy;
  }
  $("plan").disabled = state.busy || !state.scenario;
  $("simulate").disabled = state.busy || !state.scenario;
  $("play").disabled = !state.sim;
  $("scrub").disabled = !state.sim;
}

function refresh() { showMetrics(); showEvents(); showVprf(); setDownloads(); draw(); }

function invalidate() {
  state.plan = null; state.sim = null; state.vprf = null; state.playing = false; state.t = 0;
  setStatus("edited: press Plan", "");
  refresh();
}

// ------------------------------------------------------------------ loading worlds
function decodeCells(b64) {
  const text = atob(b64);
  const out = new Uint8Array(text.length);
  for (let k = 0; k < text.length; k++) out[k] = text.charCodeAt(k);
  return out;
}

async function loadMap(name, files) {
  const doc = await api("/api/map", files ? { map: name, files } : { map: name });
  doc.cells = decodeCells(doc.cells);
  return doc;
}

function syncRobotInputs() {
  const r = state.scenario.robot || {};
  $("radius").value = r.radius === undefined ? 0.15 : r.radius;
  $("margin").value = r.margin === undefined ? 0.05 : r.margin;
}

async function loadExample(name) {
  setStatus("loading " + name + "…", "busy");
  try {
    const scenario = await api("/api/examples/" + encodeURIComponent(name));
    state.map = scenario.map ? await loadMap(scenario.map, null) : null;
    state.scenario = scenario; state.files = null; state.poly = [];
    syncRobotInputs();
    fitView(); invalidate();
    setStatus("loaded " + (scenario.name || name) + ": press Plan", "");
  } catch (err) {
    setStatus("error: " + err.message, "err"); showError(err.message);
  }
}

function readBase64(file) {
  return new Promise((resolve, reject) => {
    const reader = new FileReader();
    reader.onload = () => resolve(String(reader.result).split(",", 2)[1] || "");
    reader.onerror = () => reject(new Error(file.name + ": could not be read"));
    reader.readAsDataURL(file);
  });
}

function clearCells(map, radius) {
  // Chessboard distance (in cells) from each cell to the nearest blocked one (two passes),
  // then the cells at least `radius` (m) from any blocked square.
  const w = map.width, h = map.height, big = w + h;
  const d = new Int32Array(w * h);
  for (let k = 0; k < w * h; k++) d[k] = map.cells[k] === 0 ? big : 0;
  for (let j = 0; j < h; j++) for (let i = 0; i < w; i++) {
    const k = j * w + i;
    if (!d[k]) continue;
    let v = d[k];
    if (i > 0) v = Math.min(v, d[k - 1] + 1);
    if (j > 0) {
      v = Math.min(v, d[k - w] + 1);
      if (i > 0) v = Math.min(v, d[k - w - 1] + 1);
      if (i < w - 1) v = Math.min(v, d[k - w + 1] + 1);
    }
    d[k] = v;
  }
  for (let j = h - 1; j >= 0; j--) for (let i = w - 1; i >= 0; i--) {
    const k = j * w + i;
    if (!d[k]) continue;
    let v = d[k];
    if (i < w - 1) v = Math.min(v, d[k + 1] + 1);
    if (j < h - 1) {
      v = Math.min(v, d[k + w] + 1);
      if (i < w - 1) v = Math.min(v, d[k + w + 1] + 1);
      if (i > 0) v = Math.min(v, d[k + w - 1] + 1);
    }
    d[k] = v;
  }
  const need = Math.ceil(radius / map.resolution + 0.5) + 1;  // a little more than radius
  return (k) => d[k] >= need;
}

function freeNear(map, corner, radius) {
  const clear = clearCells(map, radius);
  let best = null, bestD = Infinity;
  for (let j = 0; j < map.height; j++) for (let i = 0; i < map.width; i++) {
    if (!clear(j * map.width + i)) continue;
    const dd = (i - corner[0]) ** 2 + (j - corner[1]) ** 2;
    if (dd < bestD) { bestD = dd; best = [i, j]; }
  }
  return best && [round3(map.origin[0] + best[0] * map.resolution), round3(map.origin[1] + best[1] * map.resolution)];
}

function showUploaded(name) {
  const select = $("example");
  let option = select.querySelector("option[value='']");
  if (!option) {
    option = document.createElement("option");
    option.value = "";
    select.prepend(option);
  }
  option.textContent = "(uploaded) " + name;
  select.value = "";
}

async function uploadMap(fileList) {
  const files = {};
  for (const f of fileList) files[f.name] = await readBase64(f);
  const names = Object.keys(files);
  const main = names.find((n) => /\.ya?ml$/i.test(n)) || names.find((n) => /\.map$/i.test(n)) || names[0];
  if (!main) return;
  setStatus("reading " + main + "…", "busy");
  try {
    const map = await loadMap(main, files);
    const robot = { radius: Math.max(0, Number($("radius").value) || 0), margin: Math.max(0, Number($("margin").value) || 0) };
    const radius = robot.radius + robot.margin;
    const start = freeNear(map, [0, 0], radius), goal = freeNear(map, [map.width - 1, map.height - 1], radius);
    if (!start || !goal) throw new Error(main + ": no free cell " + radius + " m from the obstacles");
    state.map = map; state.files = files; state.poly = [];
    state.scenario = { name: main.replace(/\.[^.]+$/, ""), map: main, start, goal, robot };
    showUploaded(main);
    fitView(); invalidate();
    setStatus("uploaded " + main + " (" + map.width + " x " + map.height + " cells): press Plan", "");
  } catch (err) {
    setStatus("error: " + err.message, "err"); showError(err.message);
  }
}

// ------------------------------------------------------------------ plan and simulate
async function runPlan() {
  if (!state.scenario || state.busy) return;
  state.busy = true; state.sim = null; state.playing = false; setDownloads();
  setStatus("planning…", "busy");
  const body = requestBody();
  try {
    const g = gridInfo();
    const small = !state.map && (g.m + 1) * (g.n + 1) <= 40000;
    const [plan, vprf] = await Promise.all([
      api("/api/plan?" + planQuery({ pieces: "true" }), body),
      small ? api("/api/vprf", body).catch(() => null) : Promise.resolve(null),
    ]);
    state.plan = plan; state.vprf = vprf;
    const m = plan.metrics || {};
    if (plan.status === "ok") {
      setStatus("ok: curve " + fmt(m.curve_length, "m") + " in " + fmt(m.plan_seconds * 1000, "ms"), "ok");
    } else {
      setStatus("plan failed: " + plan.status, "err");
    }
  } catch (err) {
    state.plan = null;
    setStatus("error: " + err.message, "err"); state.busy = false; refresh(); showError(err.message);
    return;
  }
  state.busy = false; refresh();
}

async function runSimulation() {
  if (!state.scenario || state.busy) return;
  state.busy = true; state.playing = false; setDownloads();
  setStatus("simulating…", "busy");
  try {
    const sim = await api("/api/simulate?plans=true", requestBody());
    state.sim = sim; state.t = 0;
    if (!state.plan && sim.plans && sim.plans.length) state.plan = null;
    setStatus("run " + sim.status + ": " + fmt(sim.metrics.time, "s") + ", " + fmt(sim.metrics.replans) + " replans", sim.status === "reached" ? "ok" : "err");
    state.busy = false; refresh();
    play(true);
  } catch (err) {
    state.busy = false;
    setStatus("error: " + err.message, "err"); refresh(); showError(err.message);
  }
}

async function download(which, format) {
  const doc = which === "plan" ? state.plan : state.sim;
  if (!doc) return;
  let blob, name;
  if (format === "json") {
    const copy = Object.assign({}, doc);
    delete copy.pieces; delete copy.plans;  // the CLI's object
    blob = new Blob([JSON.stringify(copy, null, 1)], { type: "application/json" });
    name = which + ".json";
  } else {
    const path = which === "plan" ? "/api/plan?" + planQuery({ format }) : "/api/simulate?format=" + format;
    try {
      const text = await api(path, requestBody());
      blob = new Blob([text], { type: format === "csv" ? "text/csv" : "application/yaml" });
      name = which + (format === "csv" ? ".csv" : ".yaml");
    } catch (err) { setStatus("error: " + err.message, "err"); return; }
  }
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob); a.download = name;
  document.body.appendChild(a); a.click(); a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

// ------------------------------------------------------------------ playback
function endTime() { const t = state.sim.trajectory.t; return t.length ? t[t.length - 1] : 0; }

function seek(t) {
  if (!state.sim) return;
  state.t = Math.max(0, Math.min(endTime(), t));
  const end = endTime();
  $("scrub").value = end > 0 ? Math.round((state.t / end) * 1000) : 0;
  $("clock").textContent = state.t.toFixed(2) + " / " + end.toFixed(2) + " s";
  showEvents(); draw();
}

function play(on) {
  if (!state.sim) return;
  state.playing = on;
  if (on && state.t >= endTime()) state.t = 0;
  $("play").innerHTML = on ? "&#10073;&#10073;" : "&#9654;";
  state.lastFrame = performance.now();
  if (on) requestAnimationFrame(tick);
}

function tick(now) {
  if (!state.playing || !state.sim) return;
  const dt = (now - state.lastFrame) / 1000;
  state.lastFrame = now;
  seek(state.t + dt * Number($("speed").value));
  if (state.t >= endTime()) { play(false); return; }
  requestAnimationFrame(tick);
}

// ------------------------------------------------------------------ editing
function hitObstacle(p) {
  const obstacles = state.scenario.obstacles || [];
  const canvas = $("canvas");
  const ctx = canvas.getContext("2d");
  const q = px(p);
  const dpr = window.devicePixelRatio || 1;
  for (let k = obstacles.length - 1; k >= 0; k--) {
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    shapePath(ctx, obstacles[k]);
    if (ctx.isPointInPath(q[0] * dpr, q[1] * dpr)) return k;
  }
  return -1;
}

function hitRoute(p) {
  for (const key of ["start", "goal"]) {
    const r = state.scenario[key];
    if (r && Math.hypot(r[0] - p[0], r[1] - p[1]) * view.s < 10) return key;
  }
  return null;
}

function translate(o, dx, dy) {
  const shift = (p) => [round3(p[0] + dx), round3(p[1] + dy)];
  if (o.type === "circle") o.center = shift(o.center);
  else if (o.type === "rectangle") { o.min = shift(o.min); o.max = shift(o.max); }
  else o.points = o.points.map(shift);
}

function setRoute(key, p) {
  const s = state.scenario;
  if (s.mission) {
    const w = s.mission.waypoints;
    delete s.mission;
    s.start = w[0]; s.goal = w[1];
  }
  delete s.start_heading; delete s.goal_heading;
  s[key] = snap(p);
}

function pointerWorld(ev) {
  const rect = $("canvas").getBoundingClientRect();
  return world(ev.clientX - rect.left, ev.clientY - rect.top);
}

function closePolygon() {
  if (state.poly.length >= 3) {
    state.scenario.obstacles = (state.scenario.obstacles || []).concat([{ type: "polygon", points: state.poly.map((p) => [round3(p[0]), round3(p[1])]) }]);
    state.poly = []; invalidate();
  }
}

function onDown(ev) {
  if (!state.scenario || !view.box) return;
  const p = pointerWorld(ev);
  const tool = state.tool;
  $("canvas").setPointerCapture(ev.pointerId);
  if (tool === "start" || tool === "goal") { setRoute(tool, p); invalidate(); return; }
  if (tool === "circle" || tool === "rectangle") { state.drag = { kind: tool, from: p }; return; }
  if (tool === "polygon") {
    if (state.poly.length >= 3 && Math.hypot(state.poly[0][0] - p[0], state.poly[0][1] - p[1]) * view.s < 9) { closePolygon(); return; }
    const last = state.poly[state.poly.length - 1];
    if (!last || Math.hypot(last[0] - p[0], last[1] - p[1]) * view.s > 3) state.poly.push(p);
    draw(); return;
  }
  if (tool === "erase") {
    const k = hitObstacle(p);
    if (k >= 0) { state.scenario.obstacles.splice(k, 1); invalidate(); }
    return;
  }
  const route = hitRoute(p);
  if (route) { state.drag = { kind: "route", key: route }; return; }
  const k = hitObstacle(p);
  if (k >= 0) state.drag = { kind: "move", index: k, last: p };
}

function onMove(ev) {
  if (!state.scenario || !view.box) return;
  const p = pointerWorld(ev);
  state.hover = p;
  $("hint").textContent = "x " + p[0].toFixed(2) + " m, y " + p[1].toFixed(2) + " m  ·  tool: " + state.tool;
  const d = state.drag;
  if (!d) { if (state.poly.length) draw(); return; }
  if (d.kind === "circle") d.radius = Math.hypot(p[0] - d.from[0], p[1] - d.from[1]);
  else if (d.kind === "rectangle") d.to = p;
  else if (d.kind === "move") {
    translate(state.scenario.obstacles[d.index], p[0] - d.last[0], p[1] - d.last[1]); d.last = p;
    state.plan = null; state.sim = null; state.vprf = null;
  } else if (d.kind === "route") { setRoute(d.key, p); state.plan = null; state.sim = null; }
  draw();
}

function onUp() {
  const d = state.drag;
  state.drag = null;
  if (!d) return;
  const obstacles = state.scenario.obstacles || [];
  if (d.kind === "circle" && d.radius * view.s > 3) {
    obstacles.push({ type: "circle", center: [round3(d.from[0]), round3(d.from[1])], radius: round3(d.radius) });
  } else if (d.kind === "rectangle" && d.to) {
    const lo = [round3(Math.min(d.from[0], d.to[0])), round3(Math.min(d.from[1], d.to[1]))];
    const hi = [round3(Math.max(d.from[0], d.to[0])), round3(Math.max(d.from[1], d.to[1]))];
    if (hi[0] > lo[0] && hi[1] > lo[1]) obstacles.push({ type: "rectangle", min: lo, max: hi });
  }
  state.scenario.obstacles = obstacles;
  invalidate();
}

function setTool(tool) {
  state.tool = tool; state.poly = [];
  for (const b of $("tools").querySelectorAll("button")) b.classList.toggle("on", b.dataset.tool === tool);
  draw();
}

function setRobot() {
  if (!state.scenario) return;
  const r = Object.assign({}, state.scenario.robot || {});
  const radius = Number($("radius").value), margin = Number($("margin").value);
  if (isFinite(radius) && radius >= 0) r.radius = radius;
  if (isFinite(margin) && margin >= 0) r.margin = margin;
  state.scenario.robot = r;
  invalidate();
}

// ------------------------------------------------------------------ start-up
async function start() {
  for (const box of document.querySelectorAll("[data-layer]")) {
    state.layers[box.dataset.layer] = box.checked;
    box.addEventListener("change", () => { state.layers[box.dataset.layer] = box.checked; draw(); });
  }
  for (const b of $("tools").querySelectorAll("button")) b.addEventListener("click", () => setTool(b.dataset.tool));
  for (const b of document.querySelectorAll("[data-download]")) b.addEventListener("click", () => download(b.dataset.download, b.dataset.format));
  $("example").addEventListener("change", (ev) => loadExample(ev.target.value));
  $("upload").addEventListener("change", (ev) => { if (ev.target.files.length) uploadMap(ev.target.files); });
  $("plan").addEventListener("click", runPlan);
  $("simulate").addEventListener("click", runSimulation);
  $("clear").addEventListener("click", () => { if (state.scenario) { state.scenario.obstacles = []; invalidate(); } });
  $("radius").addEventListener("change", setRobot);
  $("margin").addEventListener("change", setRobot);
  for (const id of ["objective", "moves", "curve", "legs"]) $(id).addEventListener("change", () => { if (state.plan) invalidate(); });
  $("play").addEventListener("click", () => play(!state.playing));
  $("scrub").addEventListener("input", (ev) => { play(false); seek((Number(ev.target.value) / 1000) * endTime()); });
  const canvas = $("canvas");
  canvas.addEventListener("pointerdown", onDown);
  canvas.addEventListener("pointermove", onMove);
  canvas.addEventListener("pointerup", onUp);
  canvas.addEventListener("dblclick", () => { if (state.tool === "polygon") closePolygon(); });
  window.addEventListener("keydown", (ev) => {
    if (ev.key === "Escape") { state.poly = []; state.drag = null; draw(); }
    if (ev.key === "Enter" && state.tool === "polygon") closePolygon();
  });
  new ResizeObserver(() => { fitView(); draw(); }).observe(canvas);
  try {
    state.examples = await api("/api/examples");
  } catch (err) { setStatus("error: " + err.message, "err"); return; }
  const select = $("example");
  for (const kind of ["scenario", "map"]) {
    const group = document.createElement("optgroup");
    group.label = kind === "scenario" ? "scenarios" : "maps";
    for (const e of state.examples.filter((x) => x.kind === kind)) {
      const o = document.createElement("option");
      o.value = e.name; o.textContent = e.title; o.title = e.about;
      group.appendChild(o);
    }
    select.appendChild(group);
  }
  const first = state.examples.find((e) => e.name === "two_obstacles") || state.examples[0];
  if (first) { select.value = first.name; await loadExample(first.name); }
  setDownloads();
}

start();

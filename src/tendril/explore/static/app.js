// tendril explorer: the page's state lives in its URL (query string); every change asks the server
// for the new view (/api/view), at most one request in flight, the newest one waiting (coalescing).
"use strict";

const CLIENT = Math.random().toString(36).slice(2);
const T_ = window.__tendril = { seq: 0, rendered: 0, latencies: [], phases: [], errors: 0, lastQuery: null };

// slider specs: [min, max] (a function of the state where it depends on it), log scale, label
const SPECS = {
  Lambda: { label: "Lambda = I2/I1", range: () => [0.01, 100], log: true },
  Gamma: { label: "Gamma = muJ/EI1", range: () => [0.05, 1.33] },
  nu: { label: "Poisson ratio nu", range: () => [-0.24, 0.5] },
  T: { label: "tension T", range: s => [0.001, 0.999 / gamma(s)] },
  mu: { label: "mu", range: s => [-0.999 / Math.sqrt(gamma(s)), -0.001] },
  ext: { label: "extension delta", range: () => [0.001, 0.999] },
  D: { label: "rod diameter D (1/K)", range: () => [0, 3] },
  turns: { label: "helix turns shown", range: () => [0.5, 10] },
  N: { label: "natural turns N", range: () => [1, 4] },
  z: { label: "end distance z/L", range: () => [0.05, 0.999] },
  E: { label: "Young's modulus E (Pa)", range: () => [1e4, 1e12], log: true },
  wire: { label: "wire diameter (m)", range: () => [1e-5, 1e-1], log: true },
  R: { label: "coil radius 1/K (m)", range: () => [1e-4, 1], log: true },
  F: { label: "force F (N)", range: s => [0, 0.999 * fmaxSI(s)] },
};
const DEFAULTS = {
  units: "scaled", ratio: "gamma", load: "mu", rod: "infinite",
  v: { N: "2", z: "0.8", Lambda: "1", Gamma: "0.75", nu: "0.45", T: "1.1", mu: "-0.1", ext: "0.5", D: "0.5", turns: "3",
       E: "3e6", wire: "0.002", R: "0.005", F: "0.05" },
};
let state = JSON.parse(JSON.stringify(DEFAULTS));
let last = null;   // the last good view (its picture stays when a request fails)

function num(x) { const v = Number(x); return Number.isFinite(v) ? v : NaN; }
function gamma(s) {
  const g = s.ratio === "poisson" ? 1 / (1 + num(s.v.nu)) : num(s.v.Gamma);
  return Number.isFinite(g) && g > 0 ? g : 0.75;
}
function fmaxSI(s) {  // K^2/Gamma EI1 K^2 for a round wire: (1 + nu) E pi d^4 / (64 R^2)
  const f = (1 + num(s.v.nu)) * num(s.v.E) * Math.PI * num(s.v.wire) ** 4 / (64 * num(s.v.R) ** 2);
  return Number.isFinite(f) && f > 0 ? f : 1;
}
function visible(s) {
  if (s.units === "si") return ["E", "nu", "wire", "R", "F", "turns"];
  const ratio = s.ratio === "poisson" ? ["nu"] : ["Lambda", "Gamma"];
  return s.rod === "finite" ? [...ratio, "N", "z", "D"] : [...ratio, s.load, "D", "turns"];
}

// -- the URL ------------------------------------------------------------------------------------
function queryOf(s) {
  const p = new URLSearchParams();
  if (s.units === "si") p.set("units", "si");
  for (const k of visible(s)) if (k !== "turns" || s.v.turns !== "3") p.set(k, s.v[k]);
  return p.toString();
}
function stateOf(search) {
  const p = new URLSearchParams(search), s = JSON.parse(JSON.stringify(DEFAULTS));
  s.units = p.get("units") === "si" ? "si" : "scaled";
  if (p.has("nu") && s.units === "scaled") s.ratio = "poisson";
  for (const k of ["T", "mu", "ext"]) if (p.has(k)) s.load = k;
  if ((p.has("N") || p.has("z")) && s.units === "scaled") s.rod = "finite";
  for (const [k, v] of p) if (k in s.v) s.v[k] = v;
  return s;
}

// -- controls -----------------------------------------------------------------------------------
const POS = 1000;
function toPos(k, x) {
  const [lo, hi] = SPECS[k].range(state), v = num(x);
  if (!Number.isFinite(v)) return null;
  const t = SPECS[k].log ? Math.log(v / lo) / Math.log(hi / lo) : (v - lo) / (hi - lo);
  return Math.round(POS * Math.min(1, Math.max(0, t)));
}
function fromPos(k, p) {
  const [lo, hi] = SPECS[k].range(state), t = p / POS;
  const v = SPECS[k].log ? lo * (hi / lo) ** t : lo + t * (hi - lo);
  return String(Number(v.toPrecision(5)));
}
function buildControls() {
  const box = document.getElementById("sliders");
  box.textContent = "";
  for (const k of visible(state)) {
    const div = document.createElement("div");
    div.className = "ctl"; div.id = "ctl-" + k;
    div.innerHTML = `<label for="v-${k}"><span>${SPECS[k].label}</span>
      <input type="text" id="v-${k}" name="${k}" inputmode="decimal" autocomplete="off"></label>
      <input type="range" id="s-${k}" min="0" max="${POS}" step="1" aria-label="${SPECS[k].label}">`;
    box.appendChild(div);
    const text = div.querySelector("input[type=text]"), slider = div.querySelector("input[type=range]");
    text.value = state.v[k];
    const p = toPos(k, state.v[k]); if (p !== null) slider.value = p;
    slider.addEventListener("input", () => { state.v[k] = text.value = fromPos(k, Number(slider.value)); changed(k); });
    text.addEventListener("change", () => {
      state.v[k] = text.value.trim();
      const q = toPos(k, state.v[k]); if (q !== null) slider.value = q;
      changed(k);
    });
  }
  document.querySelectorAll("input[name=units]").forEach(r => { r.checked = r.value === state.units; });
  document.getElementById("scaled-controls").hidden = state.units === "si";
  document.getElementById("ratio-mode").value = state.ratio;
  document.getElementById("load-mode").value = state.load;
  document.getElementById("rod-mode").value = state.rod;
  document.getElementById("load-row").hidden = state.rod === "finite";
}
function resync() {  // slider positions whose range depends on other values
  for (const k of visible(state)) {
    const p = toPos(k, state.v[k]), el = document.getElementById("s-" + k);
    if (p !== null && el) el.value = p;
  }
}
function changed(k) {
  if (["Gamma", "nu", "E", "wire", "R"].includes(k)) resync();
  request();
}

// -- requests -----------------------------------------------------------------------------------
let inflight = false, pending = null;
function request() {
  const q = queryOf(state);
  history.replaceState(null, "", "?" + q);
  pending = { q, t0: performance.now(), seq: ++T_.seq };
  pump();
}
async function pump() {
  if (inflight || !pending) return;
  const job = pending; pending = null; inflight = true;
  try {
    const r = await fetch("/api/view?" + job.q, { headers: { "X-Tendril-Client": CLIENT, "X-Tendril-Seq": String(job.seq) } });
    const body = await r.json();
    if (r.ok) {
      await render(body, job);
      showError(null);
    } else if (r.status !== 409) {
      showError(body.message || r.statusText);
    }
  } catch (e) {
    showError("the explorer's server does not answer (" + e + "); is `tendril explore` still running?");
  } finally {
    inflight = false;
    T_.done = job.seq;
    if (pending) pump();
  }
}
function showError(message) {
  const el = document.getElementById("error");
  document.querySelectorAll(".ctl.invalid").forEach(c => c.classList.remove("invalid"));
  if (message === null) { el.hidden = true; el.textContent = ""; return; }
  T_.errors += 1;
  el.hidden = false;
  el.textContent = message + (last ? "\n(the picture shows the last view that worked)" : "");
  const m = /^(\w+) = /.exec(message);  // the validators name the parameter first
  const names = { T: "T", tension: "T", Lambda: "Lambda", Gamma: "Gamma", mu: "mu", nu: "nu", D: "D", ext: "ext",
                  E: "E", wire: "wire", R: "R", F: "F", turns: "turns", poisson: "nu", N: "N", z: "z" };
  if (m && names[m[1]]) document.getElementById("ctl-" + names[m[1]])?.classList.add("invalid");
}

// -- drawing ------------------------------------------------------------------------------------
function bytes(b64) { const s = atob(b64), a = new Uint8Array(s.length); for (let i = 0; i < s.length; i++) a[i] = s.charCodeAt(i); return a.buffer; }
const f32 = b64 => new Float32Array(bytes(b64));
const i8 = b64 => new Int8Array(bytes(b64));
// the faces of tendril.tube_mesh(..., caps=True) with n rings of m sides: two triangles per quad between
// rings, then a fan at each end (its vertices after the rings: rim0, centre0, rim1, centre1); the same
// for every view with the same n and m, so they are built once and kept
const FACES = new Map();
function tubeFaces(n, m) {
  const key = n + "," + m;
  if (FACES.has(key)) return FACES.get(key);
  const q = (n - 1) * m, nf = 2 * q + 2 * m, I = new Int32Array(nf), J = new Int32Array(nf), K = new Int32Array(nf);
  for (let r = 0; r < n - 1; r++) for (let j = 0; j < m; j++) {
    const f = r * m + j, a = r * m + j, b = r * m + (j + 1) % m, c = a + m, d = b + m;
    I[f] = a; J[f] = b; K[f] = d; I[q + f] = a; J[q + f] = d; K[q + f] = c;
  }
  const base = n * m, c0 = base + m, c1 = base + 2 * m + 1;
  for (let j = 0; j < m; j++) {
    const f = 2 * q + j, g = 2 * q + m + j;
    I[f] = c0; J[f] = base + (j + 1) % m; K[f] = base + j;
    I[g] = c1; J[g] = c0 + 1 + j; K[g] = c0 + 1 + (j + 1) % m;
  }
  if (FACES.size > 16) FACES.clear();
  const out = { i: I, j: J, k: K };
  FACES.set(key, out);
  return out;
}
function tubeHand(hand, m) {  // the handedness of each ring -> of each vertex (the caps: their end ring's)
  const n = hand.length, h = new Float32Array(n * m + 2 * (m + 1));
  for (let r = 0; r < n; r++) h.fill(hand[r], r * m, (r + 1) * m);
  h.fill(hand[0], n * m, n * m + m + 1); h.fill(hand[n - 1], n * m + m + 1);
  return h;
}
// the 3-D view's box: the data's bounds rounded outward to a grid (a power of 2, about 1/16 of each
// side) with the data's aspect ratio (normalised as Plotly's aspectmode "data" does), so that a slider
// step keeps the box and Plotly does not rebuild the scene's axes (a new box each time: ~40 ms in
// software WebGL)
function sceneBox(xyz) {
  const lo = xyz.map(a => a.reduce((m, v) => Math.min(m, v), Infinity)), hi = xyz.map(a => a.reduce((m, v) => Math.max(m, v), -Infinity));
  const ranges = lo.map((l, i) => {
    const g = 2 ** Math.round(Math.log2(Math.max(hi[i] - l, 1e-9) / 16));
    return [g * Math.floor(l / g), g * Math.ceil(hi[i] / g)];
  });
  const len = ranges.map(r => r[1] - r[0]), m = Math.cbrt(len[0] * len[1] * len[2]);  // as Plotly's aspectmode "data"
  return { ranges, ratio: { x: len[0] / m, y: len[1] / m, z: len[2] / m } };
}
// nothing in the 3-D view is hovered (hoverinfo "skip"), but Plotly's WebGL scene still draws every
// object a second time into a picking buffer and reads it back after each redraw, which in software
// WebGL doubles the drawing and waits for it (~80 ms); objects without pick slots are left out of it
function noPicking(gd) {
  const glplot = gd._fullLayout?.scene?._scene?.glplot;
  for (const obj of glplot?.objects ?? []) {
    if (!obj.pickSlots) continue;
    Object.getPrototypeOf(obj).pickSlots = 0;
    glplot.remove(obj); glplot.add(obj);  // re-counts the pick slots (and frees the unused buffers)
  }
}
const AX = { type: "linear", zeroline: false, gridcolor: "#eee" };  // the type given: no scan of the data for dates
// the 2-D curves are hairlines: wider strokes cost twice the rasterising of the 2-D panels without a GPU
// (~40 ms a move in software)
const LINE = 1;
const BASE = { margin: { l: 50, r: 10, t: 30, b: 40 }, font: { size: 11 }, legend: { orientation: "h", y: -0.25 },
               paper_bgcolor: "#fff", plot_bgcolor: "#fff" };
const CONFIG = { displaylogo: false, responsive: true };
// the 3-D view draws at the screen's pixel ratio (Plotly's default, 2, makes four times the pixels on a
// plain screen: ~20 ms more per redraw in software WebGL); the PNG download has its own ratio
const CONFIG3D = { ...CONFIG, plotGlPixelRatio: Math.min(2, Math.max(1, window.devicePixelRatio || 1)) };
// a range around [lo, hi] (padded by 2% of its span) rounded outward to a grid of about 1/16 of the
// span (a power of 2), so that a slider step keeps the axes and their ticks and only the curves are
// redrawn; nearly constant data get a span of 10% of their size (at least 1e-3); undefined (Plotly's
// autorange) without finite data
function gridRange(lo, hi) {
  if (!(hi >= lo) || !Number.isFinite(hi - lo)) return undefined;
  const span = Math.max(hi - lo, 0.1 * Math.max(Math.abs(lo), Math.abs(hi)), 1e-3), mid = 0.5 * (lo + hi);
  lo = Math.min(lo, mid - 0.5 * span); hi = Math.max(hi, mid + 0.5 * span);
  const g = 2 ** Math.round(Math.log2(span / 16));
  return [g * Math.floor((lo - 0.02 * span) / g), g * Math.ceil((hi + 0.02 * span) / g)];
}
function bounds(...arrays) {
  let lo = Infinity, hi = -Infinity;
  for (const a of arrays) for (const v of a) { if (v < lo) lo = v; if (v > hi) hi = v; }
  return [lo, hi];
}

async function render(v, job) {
  const t1 = performance.now();
  const tube = v.tube, pr = v.profiles, pl = v.plane, sp = v.spring, n = v.numbers;
  const s = f32(pr.s), curv = f32(pr.curvature), twist = f32(pr.twist);
  const rod = [{
    // the helix axis (e3) drawn horizontally: page (x, y, z) = rod (z, x, y)
    type: "mesh3d", x: f32(tube.z), y: f32(tube.x), z: f32(tube.y), ...tubeFaces(tube.rings, tube.sides),
    intensity: tubeHand(i8(tube.hand), tube.sides), cmin: -1, cmax: 1, showscale: false, hoverinfo: "skip", name: "rod",
    colorscale: [[0, "#1f77b4"], [0.5, "#1f77b4"], [0.5, "#d62728"], [1, "#d62728"]],
    lighting: { ambient: 0.45, diffuse: 0.8, specular: 0.25, roughness: 0.6 }, lightposition: { x: 1e4, y: 1e4, z: 2e4 },
  }, {
    type: "scatter3d", mode: "markers", x: v.contacts.z, y: v.contacts.x, z: v.contacts.y, name: "self-contact",
    marker: { size: 4, color: "#000" }, hoverinfo: "skip",
  }];
  const box = sceneBox([rod[0].x, rod[0].y, rod[0].z]);
  // axes drawn as nothing (not visible: false, with which Plotly ignores the range and the ticks)
  // (type "linear": otherwise Plotly scans every coordinate for dates to guess the axis type, each time)
  const noax = r => ({ type: "linear", autorange: false, range: r, tickvals: [], showgrid: false, showline: false, zeroline: false,
    showticklabels: false, showbackground: false, showspikes: false, title: { text: "" } });
  const rodLayout = { margin: { l: 0, r: 0, t: 0, b: 0 }, showlegend: false, uirevision: "rod",
    scene: { aspectmode: "manual", aspectratio: box.ratio, xaxis: noax(box.ranges[0]), yaxis: noax(box.ranges[1]),
             zaxis: noax(box.ranges[2]), camera: { eye: { x: 0.0, y: 2.6, z: 1.3 } } } };
  // the three 2-D views are the panels of one figure (one redraw instead of three)
  const plane = [
    { x: pl.ellipse.kappa, y: pl.ellipse.tau, mode: "lines", name: "ellipse (50)", line: { color: "#999", dash: "dash", width: LINE } },
    // the region allowed for diameter D (Fig. 13) and its mirror image (contact depends on |tau| only)
    ...(pl.boundary ? [1, -1].map(sign => ({ x: pl.boundary.kappa, y: pl.boundary.tau.map(t => sign * t), mode: "lines",
      name: "contact boundary for D", showlegend: sign > 0, legendgroup: "boundary", line: { color: "#2ca02c", width: LINE },
      fill: "toself", fillcolor: "rgba(44,160,44,0.07)" })) : []),
    { x: curv, y: twist, mode: "lines", name: "orbit", line: { color: "#333", width: LINE } },
    { x: pl.helices.kappa, y: pl.helices.tau, mode: "markers", name: "helices X+, X-",
      marker: { size: 9, color: ["#d62728", "#1f77b4"] } },
  ];
  const prof = [
    { x: s, y: curv, mode: "lines", name: "curvature", line: { color: "#9467bd", width: LINE }, xaxis: "x2", yaxis: "y2" },
    { x: s, y: twist, mode: "lines", name: "twist kappa3", line: { color: "#ff7f0e", width: LINE }, xaxis: "x2", yaxis: "y2" },
  ];
  const spring = [
    { x: sp.ext, y: sp.T, mode: "lines", name: "perversion spring (60)", line: { color: "#555", width: LINE }, xaxis: "x3", yaxis: "y3" },
    { x: [sp.point[0]], y: [sp.point[1]], mode: "markers", name: n.finite ? "clamped rod (z/L, T)" : "current load", marker: { size: 10, color: "#d62728" },
      xaxis: "x3", yaxis: "y3" },
  ];
  const tauMax = 0.6 * n.K / Math.sqrt(n.Gamma);
  const title = (text, x) => ({ text, x, y: 1.06, xref: "paper", yref: "paper", showarrow: false, font: { size: 13 } });
  // transition (of no duration): when only the curves and the ranges change, Plotly redraws just those
  // (its full redraw of the three panels, legend and titles costs ~3x more)
  const plotsLayout = { ...BASE, uirevision: "plots", margin: { l: 45, r: 10, t: 28, b: 40 }, transition: { duration: 0 },
    annotations: [title("curvature-torsion plane", 0.14), title("along the rod", 0.5), title("spring law", 0.86)],
    xaxis: { ...AX, domain: [0, 0.29], title: { text: "curvature" }, range: [0, 1.05 * n.K] },
    yaxis: { ...AX, title: { text: "twist kappa3" }, range: [-tauMax, tauMax] },
    xaxis2: { ...AX, domain: [0.36, 0.64], anchor: "y2", title: { text: "arclength s" }, range: gridRange(...bounds(s)) },
    yaxis2: { ...AX, anchor: "x2", range: gridRange(...bounds(curv, twist)) },
    xaxis3: { ...AX, domain: [0.71, 1], anchor: "y3", title: { text: "extension delta" }, range: [0, 1] },
    yaxis3: { ...AX, anchor: "x3", title: { text: "tension T" }, range: gridRange(...bounds(sp.T, [sp.point[1]])) } };
  // the numbers, the links and the status first, in the same task as the views: a change after the
  // awaited 2-D update (when its axes change, Plotly's transition draws the curves a task later) could
  // miss the views' frame and cost a frame of its own; the latency shown is the previous picture's
  numbers(n);
  for (const f of ["csv", "json", "stl", "obj"]) document.getElementById("dl-" + f).href = "/api/download/" + f + "?" + job.q;
  document.getElementById("python-code").value = v.python;
  const prev = T_.latencies.length ? `, last picture ${T_.latencies[T_.latencies.length - 1].toFixed(0)} ms after its change` : "";
  document.getElementById("status").textContent =
    `server ${n.compute_ms.toFixed(1)} ms (solve ${n.solve_ms.toFixed(1)} ms${n.warm_start ? ", warm start" : ""})${prev}`;
  const t2 = performance.now();
  await Plotly.react("rod3d", rod, rodLayout, CONFIG3D);
  noPicking(document.getElementById("rod3d"));
  const t3 = performance.now();
  await Plotly.react("plots", [...plane, ...prof, ...spring], plotsLayout, CONFIG);
  const t4 = performance.now();
  last = v;
  T_.lastQuery = v.query;
  await new Promise(r => requestAnimationFrame(() => r()));
  const dt = performance.now() - job.t0;
  T_.latencies.push(dt);
  // where the time went: request and answer (of which the server's computation), decoding (and the numbers), the 3-D view, the 2-D views, the frame
  T_.phases.push({ fetch: t1 - job.t0, server: n.compute_ms, decode: t2 - t1, rod3d: t3 - t2, plots2d: t4 - t3,
                   frame: performance.now() - t4, at: job.t0 });
  T_.rendered = job.seq;
}

function fmt(x) {
  if (x === null || x === undefined) return "n/a";
  if (typeof x !== "number") return String(x);
  const a = Math.abs(x);
  return a !== 0 && (a < 1e-3 || a >= 1e5) ? x.toExponential(3) : String(Number(x.toPrecision(7)));
}
const ROWS = [
  ["T", "tension T"], ["mu", "mu"], ["D", "rod diameter D"], ["kappa", "asymptotic curvature kappa"], ["tau", "torsion tau"],
  ["extension", "spring extension delta"], ["width", "perversion width"], ["length_excess", "axial length excess"],
  ["max_kappa3", "max twist kappa3"], ["kappa1_0", "kappa1 at s = 0"], ["spectrum", "spectrum at X+-"],
  ["contact_points", "self-contact points (D)"], ["contact_tension", "helices touch below T"],
  ["method", "method"], ["iterations", "iterations"], ["warm_start", "warm start"], ["drift", "first-integral drift"],
  ["connection_residual", "connection residual"], ["error_estimate", "error estimate"], ["end_distance", "end distance"],
  ["solve_ms", "solve time (ms)"], ["compute_ms", "server time (ms)"],
];
const FINITE_ROWS = [
  ["T", "end force T"], ["z", "end distance z"], ["L", "length L"], ["D", "rod diameter D"],
  ["perversions", "perversions"], ["torque", "end torque"], ["energy", "energy"], ["Lk", "link Lk"], ["Tw", "twist Tw"],
  ["Wr", "writhe Wr"], ["max_curvature", "max curvature"], ["contact_points", "self-contact points (D)"],
  ["method", "method"], ["iterations", "iterations"], ["intervals", "mesh intervals"], ["warm_start", "warm start"],
  ["bc_residual", "end-condition residual"], ["collocation_residual", "collocation residual"], ["drift", "first-integral drift"],
  ["wrench_drift", "wrench drift"], ["error_estimate", "error estimate"], ["solve_ms", "solve time (ms)"],
  ["compute_ms", "server time (ms)"],
];
const SI_ROWS = [["F_N", "force (N)"], ["kappa_per_m", "curvature (1/m)"], ["tau_per_m", "torsion (1/m)"],
  ["width_m", "width (m)"], ["length_excess_m", "length excess (m)"]];
// the table's rows are built when the set of rows changes; otherwise only the values that changed are
// written (rebuilding the table each time lays out and repaints all of it)
let numberRows = "";
function numbers(n) {
  const rows = [...(n.finite ? FINITE_ROWS : ROWS).map(([k, label]) => [k, label, n[k]]),
                ...(n.si ? SI_ROWS.map(([k, label]) => [k, label, n.si[k]]) : [])];
  const body = document.querySelector("#numbers tbody"), keys = rows.map(r => r[0]).join(",");
  if (keys !== numberRows) {
    body.textContent = "";
    for (const [key, label] of rows) {
      const tr = document.createElement("tr"), a = document.createElement("td"), b = document.createElement("td");
      a.textContent = label; b.id = "n-" + key;
      tr.append(a, b); body.appendChild(tr);
    }
    numberRows = keys;
  }
  for (const [key, , value] of rows) {
    const b = document.getElementById("n-" + key), text = fmt(value), data = String(value);
    if (b.dataset.value !== data) b.dataset.value = data;
    if (b.textContent !== text) b.textContent = text;
  }
}

// -- downloads, copy -----------------------------------------------------------------------------
async function downloadPng() {
  // the 3-D view above the three 2-D panels, in one picture
  const W = 1500, H3 = 600, H2 = 400;
  const imgs = await Promise.all([Plotly.toImage("rod3d", { format: "png", width: W, height: H3 }),
                                  Plotly.toImage("plots", { format: "png", width: W, height: H2 })]);
  const canvas = document.createElement("canvas");
  canvas.width = W; canvas.height = H3 + H2;
  const ctx = canvas.getContext("2d");
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, canvas.width, canvas.height);
  await Promise.all(imgs.map((src, i) => new Promise(res => {
    const im = new Image();
    im.onload = () => { ctx.drawImage(im, 0, i ? H3 : 0); res(); };
    im.src = src;
  })));
  const a = document.createElement("a");
  a.download = "perversion.png"; a.href = canvas.toDataURL("image/png");
  document.body.appendChild(a); a.click(); a.remove();
}
async function copyPython() {
  const box = document.getElementById("python-code"), st = document.getElementById("copy-status");
  box.hidden = false; box.select();
  try { await navigator.clipboard.writeText(box.value); st.textContent = "copied"; }
  catch (e) { st.textContent = document.execCommand("copy") ? "copied" : "select the text and copy it"; }
}

// -- start ---------------------------------------------------------------------------------------
async function start() {
  state = stateOf(location.search);
  buildControls();
  document.querySelectorAll("input[name=units]").forEach(r => r.addEventListener("change", () => {
    state.units = r.value; buildControls(); request();
  }));
  document.getElementById("ratio-mode").addEventListener("change", e => { state.ratio = e.target.value; buildControls(); request(); });
  document.getElementById("load-mode").addEventListener("change", e => { state.load = e.target.value; buildControls(); request(); });
  document.getElementById("rod-mode").addEventListener("change", e => { state.rod = e.target.value; buildControls(); request(); });
  document.getElementById("dl-png").addEventListener("click", downloadPng);
  document.getElementById("copy-python").addEventListener("click", copyPython);
  try {
    const presets = await (await fetch("/api/presets")).json(), nav = document.getElementById("presets");
    for (const [name, p] of Object.entries(presets)) {
      const b = document.createElement("button");
      b.type = "button"; b.id = "preset-" + name; b.textContent = p.label.split(" (")[0]; b.title = p.label;
      b.addEventListener("click", () => { state = stateOf(new URLSearchParams(p.query).toString()); buildControls(); request(); });
      nav.appendChild(b);
    }
  } catch (e) { showError("could not load the presets: " + e); }
  request();
}
start();

// polyshade serve: the page. Plain JavaScript, no build step, nothing loaded from elsewhere.
// The state lives in the URL's query string; every change sends it over the websocket. At most one
// state is in flight: a change made meanwhile waits, and only the latest one waiting is sent.
"use strict";

const PICTURES = ["flat", "gouraud", "phong", "truth", "error"];
const NUMERIC = new Set(["size", "samples", "level", "lu", "lv", "ld", "ka", "kd", "ks", "shin"]);
const BOOLEAN = new Set(["edges", "srgb"]);

const page = {
  info: null,
  state: {},
  socket: null,
  nextId: 1,
  inFlight: null,     // id of the request being rendered
  dragging: false,    // the pointer is down on a picture
  waiting: false,     // a change was made while one was in flight
  sentAt: {},
  arrivals: [],       // times of the frames received, for the frame rate
  last: null,         // the last frame received: what the tests read back
  lastError: null,
  frames: 0,
};
window.polyshade = page;

function $(sel) { return document.querySelector(sel); }

function showError(message) {
  const box = $("#error");
  page.lastError = message;
  if (message) {
    box.textContent = message;
    box.hidden = false;
  } else {
    box.textContent = "";
    box.hidden = true;
  }
}

function fromQuery(search) {
  const out = {};
  for (const [k, v] of new URLSearchParams(search)) {
    if (NUMERIC.has(k) && v !== "" && !isNaN(Number(v))) out[k] = Number(v);
    else if (BOOLEAN.has(k)) out[k] = (v === "1" || v === "true");
    else out[k] = v;
  }
  return out;
}

function toQuery(state) {
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(state)) {
    if (v === null || v === undefined) continue;
    q.set(k, typeof v === "boolean" ? (v ? "1" : "0") : String(v));
  }
  return q.toString();
}

function fill(select, values) {
  select.innerHTML = "";
  for (const v of values) {
    const o = document.createElement("option");
    if (typeof v === "object") { o.value = v.value; o.textContent = v.label; } else { o.value = o.textContent = v; }
    select.appendChild(o);
  }
}

function buildControls() {
  const info = page.info;
  const choices = {
    scene: info.scenes, light: info.lights, against: info.against,
    mode: info.modes.map(m => ({ value: m.name, label: m.label })),
    model: [{ value: "", label: "the scene's own" }].concat(info.models.map(m => m.name)), precision: info.precisions, interp: info.interpolations,
    raster: info.rasters, backend: info.backends,
    size: [64, 128, 256, 384, 512, 768, 1024].filter(s => s >= info.bounds.size[0] && s <= info.bounds.size[1]),
    samples: [1, 2, 3, 4].filter(s => s <= info.bounds.samples[1]),
  };
  for (const el of document.querySelectorAll("[data-key]")) {
    const key = el.dataset.key;
    if (el.tagName === "SELECT") fill(el, choices[key] || []);
    el.addEventListener(el.type === "range" ? "input" : "change", () => {
      let v;
      if (el.type === "checkbox") v = el.checked;
      else if (NUMERIC.has(key)) v = Number(el.value);
      else if (key === "model" && el.value === "") v = null;
      else v = el.value;
      page.state[key] = v;
      if (key === "scene") {  // another scene: its own lights and materials, unless moved again
        for (const k of ["ka", "kd", "ks", "shin", "level"]) delete page.state[k];
        page.state.light = "auto";
      }
      changed();
    });
  }
  $("[data-key=level]").max = String(info.bounds.level[1]);
  const presets = $("#preset");
  info.presets.forEach((p, i) => {
    const o = document.createElement("option");
    o.value = String(i);
    o.textContent = p.name;
    presets.appendChild(o);
  });
  presets.addEventListener("change", () => {
    if (presets.value === "") return;
    const p = info.presets[Number(presets.value)];
    page.state = Object.assign({}, info.default, { size: page.state.size || info.default.size }, p.state);
    $("#preset-why").textContent = p.why;
    changed();
  });
  for (const name of PICTURES) {
    const fig = document.createElement("figure");
    fig.id = "fig-" + name;
    fig.innerHTML = `<figcaption></figcaption><div class="stack"><canvas class="picture" id="pic-${name}"></canvas>` +
      `<canvas class="edges" id="edges-${name}"></canvas><canvas class="edges" id="mark-${name}"></canvas></div>`;
    $("#pictures").appendChild(fig);
    attachDrag(fig.querySelector(".stack"));
  }
}

function attachDrag(el) {
  let down = false;
  const move = (ev) => {
    const r = el.getBoundingClientRect();
    const x = (ev.clientX - r.left) / r.width, y = (ev.clientY - r.top) / r.height;
    page.state.lu = Math.round((2 * x - 1) * 1e4) / 1e4;
    page.state.lv = Math.round((1 - 2 * y) * 1e4) / 1e4;
    page.state.lu = Math.max(-1.5, Math.min(1.5, page.state.lu));
    page.state.lv = Math.max(-1.5, Math.min(1.5, page.state.lv));
    if (!page.state.light || page.state.light === "scene" || page.state.light === "auto") page.state.light = "directional";
    changed();
  };
  // while dragging, frames come without the highlight numbers (half the renders); the full frame on release
  const up = () => { if (down) { down = false; page.dragging = false; changed(); } };
  el.addEventListener("pointerdown", (ev) => {
    down = true; page.dragging = true; el.setPointerCapture(ev.pointerId); move(ev); ev.preventDefault();
  });
  el.addEventListener("pointermove", (ev) => { if (down) move(ev); });
  el.addEventListener("pointerup", up);
  el.addEventListener("pointercancel", up);
}

function syncControls() {
  const s = page.state;
  for (const el of document.querySelectorAll("[data-key]")) {
    const key = el.dataset.key;
    const out = el.parentElement.querySelector("output");
    if (el.type === "checkbox") el.checked = !!s[key];
    else if (s[key] !== undefined && s[key] !== null) el.value = String(s[key]);
    else if (el.tagName === "SELECT" && key === "model") el.value = "";
    if (out) out.textContent = (s[key] === undefined || s[key] === null) ? "scene's" : String(s[key]);
  }
  $("#lu").textContent = s.lu === undefined ? "–" : String(s.lu);
  $("#lv").textContent = s.lv === undefined ? "–" : String(s.lv);
  scheduleUrl();
  for (const name of PICTURES) {
    const e = document.getElementById("edges-" + name);
    if (e) e.hidden = !s.edges || name === "error" || name === "truth";
  }
}

// the address follows the state, at most 4 times a second (browsers throttle history updates) and at
// every frame received
let urlTimer = null;
function scheduleUrl() {
  if (urlTimer === null) urlTimer = setTimeout(flushUrl, 250);
}
function flushUrl() {
  if (urlTimer !== null) { clearTimeout(urlTimer); urlTimer = null; }
  const link = "?" + toQuery(page.state);
  $("#share").href = link;
  if (location.search !== link) history.replaceState(null, "", link);
}

function changed() {
  syncControls();
  if (page.inFlight !== null) { page.waiting = true; return; }
  send();
}

function send() {
  if (!page.socket || page.socket.readyState !== WebSocket.OPEN) { page.waiting = true; return; }
  const id = page.nextId++;
  page.inFlight = id;
  page.waiting = false;
  page.sentAt[id] = performance.now();
  page.socket.send(JSON.stringify({ id: id, state: page.state, quick: page.dragging }));
  // a new setting's first frame compiles its shaders: say so when a frame is slow to come
  setTimeout(() => { if (page.inFlight === id) $("#busy").hidden = false; }, 400);
}

function connect() {
  const url = (location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws";
  const ws = new WebSocket(url);
  page.socket = ws;
  ws.onopen = () => { page.inFlight = null; send(); };
  ws.onmessage = (ev) => received(JSON.parse(ev.data));
  ws.onclose = () => {
    if (page.leaving) return;
    page.inFlight = null;
    page.waiting = true;
    showError("lost the connection to the server; trying again");
    setTimeout(connect, 1000);
  };
}

async function received(msg) {
  const rtt = performance.now() - (page.sentAt[msg.id] || performance.now());
  delete page.sentAt[msg.id];
  if (msg.id === page.inFlight) page.inFlight = null;
  if (page.inFlight === null) $("#busy").hidden = true;
  flushUrl();
  if (msg.ok) {
    showError(null);
    page.last = msg;
    await draw(msg);
    page.frames += 1;
    const now = performance.now();
    page.arrivals.push(now);
    while (page.arrivals.length && now - page.arrivals[0] > 2000) page.arrivals.shift();
    const fps = page.arrivals.length > 1 ? (page.arrivals.length - 1) * 1000 / (now - page.arrivals[0]) : 0;
    $("#fps").textContent = `${fps.toFixed(1)} frames/s, round trip ${rtt.toFixed(0)} ms`;
    $("#stages").textContent = Object.entries(msg.stages_ms).map(([k, v]) => `${k} ${v.toFixed(1)}`).join(" · ") + " ms";
  } else if (!msg.superseded) {
    showError(`${msg.status || ""} ${msg.error}`.trim());
  }
  if (page.waiting && page.inFlight === null) send();
  document.body.dataset.frames = String(page.frames);
}

async function decode(b64) {
  const bytes = Uint8Array.from(atob(b64), c => c.charCodeAt(0));
  return createImageBitmap(new Blob([bytes], { type: "image/png" }),
    { colorSpaceConversion: "none", premultiplyAlpha: "none" });
}

function put(canvas, bitmap, width) {
  canvas.width = bitmap.width;
  canvas.height = bitmap.height;
  canvas.style.width = width + "px";
  const g = canvas.getContext("2d", { willReadFrequently: true });
  g.imageSmoothingEnabled = false;
  g.clearRect(0, 0, canvas.width, canvas.height);
  g.drawImage(bitmap, 0, 0);
}

const LABEL = { flat: "flat", gouraud: "Gouraud", phong: "Phong", truth: "truth (ray cast)", error: "error" };

async function draw(msg) {
  const shown = Math.min(msg.width, 248);
  const edges = msg.images.edges ? await decode(msg.images.edges) : null;
  for (const name of PICTURES) {
    const fig = document.getElementById("fig-" + name);
    if (!msg.images[name]) { fig.hidden = true; continue; }
    fig.hidden = false;
    put(document.getElementById("pic-" + name), await decode(msg.images[name]), shown);
    if (edges && name !== "error" && name !== "truth") put(document.getElementById("edges-" + name), edges, shown);
    let caption = LABEL[name];
    if (name === "error") caption = `|I − I ${msg.base}| of ${LABEL[msg.state.mode]}, 0 … ${fmt(msg.error_max, 4)}`;
    else if (msg.numbers[name]) caption += `, ${fmt(msg.numbers[name].gpu_ms, 2)} ms`;
    fig.querySelector("figcaption").textContent = caption;
  }
  marks(msg, shown);
  table(msg);
  $("#scene-line").textContent = `${msg.state.scene}: ${msg.faces} faces, ${msg.vertices} vertices, ` +
    `${msg.width}×${msg.height} px; numbers against the ${msg.base}` +
    (msg.analytic ? "" : " (no analytic surface: the float64 reference of the same mesh and mode)");
}

// a ring where the pointer put the light (the mirror point), on every picture
function marks(msg, shown) {
  const s = msg.state, placed = s.light === "directional" || s.light === "point" ||
    (s.light === "auto" && s.scene === "lecture");
  for (const name of PICTURES) {
    const c = document.getElementById("mark-" + name);
    if (!c) continue;
    c.width = msg.width;
    c.height = msg.height;
    c.style.width = shown + "px";
    const g = c.getContext("2d");
    g.clearRect(0, 0, c.width, c.height);
    if (!placed) continue;
    const x = (s.lu + 1) / 2 * msg.width, y = (1 - s.lv) / 2 * msg.height;
    g.strokeStyle = "rgba(120, 220, 255, 0.8)";
    g.lineWidth = Math.max(1, msg.width / 256);
    g.beginPath();
    g.arc(x, y, 5 * g.lineWidth, 0, 2 * Math.PI);
    g.stroke();
  }
}

function fmt(x, digits) {
  if (x === null || x === undefined) return "–";
  if (Array.isArray(x)) return "(" + x.map(v => Number(v).toFixed(digits)).join(", ") + ")";
  return Number(x).toFixed(digits);
}

// rows of the numbers table: [label, path into a mode's numbers, digits]
const ROWS = [
  ["RMSE", ["shading", "rmse"], 5],
  ["max error", ["shading", "max"], 4],
  ["highlight peak error", ["highlight", "peak_error"], 4],
  ["highlight peak at (x, y)", ["highlight", "peak_at"], 1],
  ["… the truth's peak at", ["highlight", "truth_peak_at"], 1],
  ["highlight position error (px)", ["highlight", "position_error"], 2],
  ["highlight area lost", ["highlight", "area_lost"], 3],
  ["Mach-band slope jump", ["mach", "slope_jump"], 5],
  ["… the truth's at the same edges", ["mach", "truth_slope_jump"], 5],
  ["silhouette error (px)", ["silhouette", "pixels"], 1],
  ["GPU ms", ["gpu_ms"], 3],
];

function table(msg) {
  const modes = page.info.modes.map(m => m.name);
  let html = "<tr><th></th>" + modes.map(m => `<th>${LABEL[m]}</th>`).join("") + "</tr>";
  for (const [label, path, digits] of ROWS) {
    html += `<tr><th>${label}</th>`;
    for (const m of modes) {
      let v = msg.numbers[m];
      for (const p of path) v = (v === null || v === undefined) ? null : v[p];
      const attr = (v === null || v === undefined) ? "" : ` data-value="${String(v)}"`;
      html += `<td data-mode="${m}" data-metric="${path.join(".")}"${attr}>${fmt(v, digits)}</td>`;
    }
    html += "</tr>";
  }
  const passes = Object.keys(msg.numbers[modes[0]].passes_ms);
  for (const p of passes) {
    html += `<tr class="pass"><th>  ${p} pass ms</th>` + modes.map(m =>
      `<td>${fmt(msg.numbers[m].passes_ms[p], 3)}</td>`).join("") + "</tr>";
  }
  $("#numbers").innerHTML = html;
}

async function start() {
  try {
    const r = await fetch("/api/info");
    page.info = await r.json();
  } catch (e) {
    showError("cannot reach the server: " + e);
    return;
  }
  buildControls();
  page.state = Object.assign({}, page.info.default, fromQuery(location.search));
  syncControls();
  connect();
}

// leaving the page (or putting it in the back-forward cache) closes its websocket, so the server forgets it
window.addEventListener("pagehide", () => { page.leaving = true; if (page.socket) page.socket.close(); });
window.addEventListener("pageshow", (ev) => { if (ev.persisted) { page.leaving = false; connect(); } });

start();

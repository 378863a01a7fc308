// trackplan serve: the page. Plain ES module, no dependencies; every number comes from the server's
// JSON API (see the server's module documentation).

const $ = (id) => document.getElementById(id);
const canvas = $('map');
const ctx = canvas.getContext('2d');

/** Everything the page shows. */
const state = {
  version: 0,
  summary: null,
  coverage: null,
  plan: null,
  o: [0, 0],
  d: [0, 0],
  value: 'sinr',
  tool: 'od',
  drag: null,       // {kind: 'o'|'d'|'station', index, at: [x, y]}
  hover: null,      // the read-out of the AU under the pointer
  layer: null,      // offscreen canvas with the hexagons drawn
  view: null,       // {s, ox, oy, w, h} metres -> CSS pixels
  tiles: new Map(), // URL -> Image
};

/** Measured times, for `trackplan serve` benchmarks: one entry per plan answered. */
const timings = [];

// ---------------------------------------------------------------------------------------------
// The API

class ApiError extends Error {
  constructor(status, body) {
    super(body && body.error ? body.error : `HTTP ${status}`);
    this.status = status;
    this.superseded = !!(body && body.superseded);
  }
}

async function api(method, path, body, options = {}) {
  const init = { method, signal: options.signal, headers: {} };
  if (body !== undefined) {
    if (typeof body === 'string') {
      init.headers['Content-Type'] = 'application/toml';
      init.body = body;
    } else {
      init.headers['Content-Type'] = 'application/json';
      init.body = JSON.stringify(body);
    }
  }
  const response = await fetch(path, init);
  const data = await response.json().catch(() => null);
  if (!response.ok) throw new ApiError(response.status, data);
  return data;
}

function message(text, isError = false) {
  const m = $('message');
  m.textContent = text;
  m.classList.toggle('error', isError);
}

// ---------------------------------------------------------------------------------------------
// Geometry: metres (x east, y north) <-> CSS pixels of the canvas

function computeView() {
  const rect = canvas.getBoundingClientRect();
  const dpr = window.devicePixelRatio || 1;
  canvas.width = Math.max(1, Math.round(rect.width * dpr));
  canvas.height = Math.max(1, Math.round(rect.height * dpr));
  const area = state.summary.area;
  const margin = 14;
  const s = Math.min((rect.width - 2 * margin) / area.width_m, (rect.height - 2 * margin) / area.height_m);
  state.view = {
    s,
    ox: (rect.width - s * area.width_m) / 2,
    oy: (rect.height - s * area.height_m) / 2,
    w: rect.width,
    h: rect.height,
    dpr,
  };
}

function toPx(x, y) {
  const v = state.view;
  return [v.ox + x * v.s, v.oy + (state.summary.area.height_m - y) * v.s];
}

function toM(px, py) {
  const v = state.view;
  return [(px - v.ox) / v.s, state.summary.area.height_m - (py - v.oy) / v.s];
}

function inArea([x, y]) {
  const a = state.summary.area;
  return x >= 0 && y >= 0 && x <= a.width_m && y <= a.height_m;
}

function clampToArea([x, y]) {
  const a = state.summary.area;
  return [Math.min(Math.max(x, 0), a.width_m), Math.min(Math.max(y, 0), a.height_m)];
}

/** The pointer's position on the canvas, CSS pixels. */
function pointer(ev) {
  const r = canvas.getBoundingClientRect();
  return [ev.clientX - r.left, ev.clientY - r.top];
}

function hexPath(c, x, y, a) {
  const h = (a * Math.sqrt(3)) / 2;
  const pts = [[x + a, y], [x + a / 2, y + h], [x - a / 2, y + h], [x - a, y], [x - a / 2, y - h], [x + a / 2, y - h]];
  pts.forEach(([px, py], i) => {
    const [qx, qy] = toPx(px, py);
    if (i === 0) c.moveTo(qx, qy);
    else c.lineTo(qx, qy);
  });
  c.closePath();
}

// ---------------------------------------------------------------------------------------------
// Drawing

/** The colour of one AU: the PNG maps' colour bar (viridis over the range), grey without a link. */
function cellColour(k) {
  const cov = state.coverage;
  const pal = cov.colours.palette;
  let v;
  let range;
  if (state.value === 'sinr') {
    if (cov.mcs[k] === null) return cov.colours.no_link;
    v = cov.sinr_db[k];
    range = cov.sinr_range;
  } else {
    v = cov.p_loss[k];
    range = cov.loss_range;
  }
  if (!range) return cov.colours.no_link;
  const t = Math.min(Math.max((v - range[0]) / (range[1] - range[0]), 0), 1);
  return pal[Math.round(t * 255)];
}

/** Draws every hexagon once into an offscreen canvas; the frames only copy it. */
function buildLayer() {
  const v = state.view;
  const cov = state.coverage;
  const layer = document.createElement('canvas');
  layer.width = canvas.width;
  layer.height = canvas.height;
  const c = layer.getContext('2d');
  c.setTransform(v.dpr, 0, 0, v.dpr, 0, 0);
  const a = cov.au_radius_m * 1.003; // a hair larger: no seams between hexagons
  const basemap = baseMapOn();
  c.globalAlpha = basemap ? 0.55 : 1;
  // One path per colour: far fewer fills than one per hexagon.
  const byColour = new Map();
  for (let k = 0; k < cov.x_m.length; k++) {
    const col = cellColour(k);
    let list = byColour.get(col);
    if (!list) byColour.set(col, (list = []));
    list.push(k);
  }
  for (const [col, list] of byColour) {
    c.beginPath();
    for (const k of list) hexPath(c, cov.x_m[k], cov.y_m[k], a);
    c.fillStyle = col;
    c.fill();
  }
  c.globalAlpha = 1;
  c.strokeStyle = '#333';
  c.lineWidth = 1;
  const area = state.summary.area;
  const [x0, y0] = toPx(0, area.height_m);
  c.strokeRect(x0, y0, area.width_m * v.s, area.height_m * v.s);
  state.layer = layer;
  drawLegend();
}

function drawLegend() {
  const cov = state.coverage;
  const range = state.value === 'sinr' ? cov.sinr_range : cov.loss_range;
  $('legend-label').textContent = state.value === 'sinr' ? 'SINR (dB), grey: no link' : 'loss P_i';
  $('legend-lo').textContent = range ? fmt(range[0], 2) : '';
  $('legend-hi').textContent = range ? fmt(range[1], 2) : '';
  const bar = $('legend-bar').getContext('2d');
  cov.colours.palette.forEach((col, i) => {
    bar.fillStyle = col;
    bar.fillRect(i, 0, 1, 12);
  });
}

function drawPath(report, kind) {
  if (!report || report.path.length === 0) return;
  const cov = state.coverage.colours;
  ctx.beginPath();
  report.path.forEach((p, i) => {
    const [x, y] = toPx(p.x_m, p.y_m);
    if (i === 0) ctx.moveTo(x, y);
    else ctx.lineTo(x, y);
  });
  ctx.lineJoin = 'round';
  ctx.lineCap = 'round';
  if (kind === 'shortest') {
    ctx.strokeStyle = cov.shortest;
    ctx.lineWidth = 5;
    ctx.setLineDash([]);
    ctx.stroke();
    ctx.strokeStyle = cov.shortest_dash;
    ctx.lineWidth = 2.5;
    ctx.setLineDash([7, 6]);
    ctx.stroke();
    ctx.setLineDash([]);
  } else {
    ctx.strokeStyle = cov.planned;
    ctx.lineWidth = 3.5;
    ctx.stroke();
  }
}

function drawMarker(p, fill, letter) {
  const [x, y] = toPx(p[0], p[1]);
  ctx.beginPath();
  ctx.arc(x, y, 10, 0, 2 * Math.PI);
  ctx.fillStyle = fill;
  ctx.fill();
  ctx.lineWidth = 1.5;
  ctx.strokeStyle = '#000';
  ctx.stroke();
  ctx.fillStyle = '#000';
  ctx.font = 'bold 12px system-ui, sans-serif';
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  ctx.fillText(letter, x, y + 0.5);
}

function stationPosition(i) {
  const d = state.drag;
  if (d && d.kind === 'station' && d.index === i) return d.at;
  const s = state.summary.stations[i];
  return [s.x_m, s.y_m];
}

function draw() {
  if (!state.view || !state.layer) return;
  const v = state.view;
  ctx.setTransform(v.dpr, 0, 0, v.dpr, 0, 0);
  ctx.clearRect(0, 0, v.w, v.h);
  if (baseMapOn()) drawTiles();
  ctx.drawImage(state.layer, 0, 0, v.w, v.h);
  if (state.hover) {
    ctx.beginPath();
    hexPath(ctx, state.hover.x_m, state.hover.y_m, state.coverage.au_radius_m);
    ctx.strokeStyle = '#000';
    ctx.lineWidth = 1.5;
    ctx.stroke();
  }
  if (state.plan) {
    drawPath(state.plan.shortest, 'shortest');
    drawPath(state.plan.planned, 'planned');
  }
  state.summary.stations.forEach((_, i) => {
    const [x, y] = toPx(...stationPosition(i));
    ctx.beginPath();
    ctx.moveTo(x, y - 8);
    ctx.lineTo(x + 7, y + 5);
    ctx.lineTo(x - 7, y + 5);
    ctx.closePath();
    ctx.fillStyle = state.coverage.colours.station;
    ctx.fill();
    ctx.strokeStyle = '#000';
    ctx.lineWidth = 1.2;
    ctx.stroke();
  });
  const o = state.drag && state.drag.kind === 'o' ? state.drag.at : state.o;
  const d = state.drag && state.drag.kind === 'd' ? state.drag.at : state.d;
  drawMarker(o, state.coverage.colours.origin, 'O');
  drawMarker(d, state.coverage.colours.destination, 'D');
}

// ---------------------------------------------------------------------------------------------
// Base map: Web Mercator tiles from the template, only when the user turns it on

function baseMapOn() {
  return $('basemap').checked && !!state.summary.geo && /\{z\}/.test($('tiles').value);
}

function drawTiles() {
  const g = state.summary.geo;
  const area = state.summary.area;
  const v = state.view;
  const lat = (y) => g.origin_lat_deg + y / g.m_per_deg_lat;
  const lon = (x) => g.origin_lon_deg + x / g.m_per_deg_lon;
  const toY = (la) => (la - g.origin_lat_deg) * g.m_per_deg_lat;
  const toX = (lo) => (lo - g.origin_lon_deg) * g.m_per_deg_lon;
  // Zoom whose tile pixels are about the canvas pixels: 156543.03 m/px at zoom 0 on the equator.
  const mPerPx = 1 / v.s;
  const z = Math.max(0, Math.min(19, Math.round(Math.log2((156543.03 * Math.cos((g.origin_lat_deg * Math.PI) / 180)) / mPerPx))));
  const n = 2 ** z;
  const tx = (lo) => Math.floor(((lo + 180) / 360) * n);
  const ty = (la) => {
    const r = (la * Math.PI) / 180;
    return Math.floor(((1 - Math.log(Math.tan(r) + 1 / Math.cos(r)) / Math.PI) / 2) * n);
  };
  const tileLon = (x) => (x / n) * 360 - 180;
  const tileLat = (y) => (Math.atan(Math.sinh(Math.PI * (1 - (2 * y) / n))) * 180) / Math.PI;
  const [x0, x1] = [tx(lon(0)), tx(lon(area.width_m))];
  const [y0, y1] = [ty(lat(area.height_m)), ty(lat(0))];
  if ((x1 - x0 + 1) * (y1 - y0 + 1) > 64) return; // never fetch more than 64 tiles for one view
  const template = $('tiles').value;
  for (let x = x0; x <= x1; x++) {
    for (let y = y0; y <= y1; y++) {
      const url = template.replace('{z}', z).replace('{x}', x).replace('{y}', y);
      let img = state.tiles.get(url);
      if (!img) {
        img = new Image();
        img.onload = () => draw();
        img.src = url;
        state.tiles.set(url, img);
      }
      if (!img.complete || img.naturalWidth === 0) continue;
      const [px0, py0] = toPx(toX(tileLon(x)), toY(tileLat(y)));
      const [px1, py1] = toPx(toX(tileLon(x + 1)), toY(tileLat(y + 1)));
      ctx.drawImage(img, px0, py0, px1 - px0, py1 - py0);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Numbers

function fmt(x, digits) {
  return x === null || x === undefined ? '—' : Number(x).toFixed(digits);
}

function setStat(kind, field, text, value) {
  const el = $(`stat-${kind}-${field}`);
  el.textContent = text;
  if (value === undefined || value === null) delete el.dataset.value;
  else el.dataset.value = String(value);
}

function renderStats() {
  const p = state.plan;
  for (const kind of ['planned', 'shortest']) {
    const r = p ? p[kind] : null;
    setStat(kind, 'delay_s', r ? `${fmt(r.delay_s, 1)} s` : '—', r && r.delay_s);
    setStat(kind, 'length_m', r ? `${fmt(r.length_m, 1)} m` : '—', r && r.length_m);
    setStat(kind, 'hops', r ? String(r.hops) : '—', r && r.hops);
    setStat(kind, 'delivery_ratio', r ? fmt(r.delivery_ratio, 4) : '—', r && r.delivery_ratio);
    setStat(kind, 'meets', r ? (r.delivery_ratio >= p.delta ? 'yes' : 'no') : '—', r && (r.delivery_ratio >= p.delta));
  }
  if (!p) {
    for (const kind of ['planned', 'shortest']) {
      setStat(kind, 'status', '—');
      setStat(kind, 'proof', '—');
    }
    $('plan-note').textContent = '';
    return;
  }
  setStat('planned', 'status', p.status, p.status);
  setStat('shortest', 'status', p.shortest ? 'found' : 'none', p.shortest ? 'found' : 'none');
  let proof;
  if (p.status === 'optimal') proof = 'optimal, proven';
  else if (p.status === 'infeasible') proof = 'no path meets delta, proven';
  else proof = `best found; any path needs ≥ ${p.lower_bound_hops ?? '?'} moves`;
  setStat('planned', 'proof', proof, p.lower_bound_hops);
  setStat('shortest', 'proof', 'fastest path, ignores delta');
  const note = [];
  if (p.reason) note.push(p.reason + '.');
  if (p.planned && p.shortest && samePath(p.planned, p.shortest)) note.push('The planned path is the shortest path.');
  note.push(`delta ${p.delta}; solved in ${fmt(p.stats.solve_ms, 1)} ms (${p.stats.labels} labels, ${p.stats.iterations} iterations); server ${fmt(p.server_ms, 1)} ms.`);
  $('plan-note').textContent = note.join(' ');
  $('plan-note').dataset.seq = String(p.seq);
}

function samePath(a, b) {
  return a.path.length === b.path.length && a.path.every((p, i) => p.id === b.path[i].id);
}

function renderReadout(r) {
  const rows = r
    ? [
        ['AU', `${r.id} (q ${r.q}, r ${r.r})`],
        ['centre', `${fmt(r.x_m, 1)}, ${fmt(r.y_m, 1)} m`],
        ['serving station', `${r.serving.index}${r.serving.label ? ' ' + r.serving.label : ''} at ${fmt(r.serving.distance_m, 1)} m`],
        ['rx power', `${fmt(r.rx_power_dbm, 2)} dBm`],
        ['SINR', `${fmt(r.sinr_db, 2)} dB`],
        ['MCS', r.mcs_name ? `${r.mcs_name} (${r.mcs_rate_mbps} Mb/s)` : 'none: no link'],
        ['BER', r.ber.toExponential(3)],
        ['frame success', r.frame_success.toFixed(6)],
        ['loss P_i', r.p_loss.toFixed(6)],
      ]
    : [['', 'move the pointer over the map']];
  const body = document.createElement('tbody');
  for (const [k, v] of rows) {
    const tr = body.insertRow();
    tr.insertCell().textContent = k;
    tr.insertCell().textContent = v;
  }
  $('readout').replaceChildren(body);
}

function renderSummary() {
  const s = state.summary;
  $('scenario-title').textContent =
    `${s.name}: ${s.area.width_m} × ${s.area.height_m} m, ${s.aus} AUs, ${s.stations.length} stations, ` +
    `${(100 * s.coverage.linked_share).toFixed(1)}% with a link`;
  const layer = $('layer');
  layer.replaceChildren(...s.layers.map((l, i) => new Option(`altitude ${l.altitude_m} m`, String(i))));
  layer.disabled = s.layers.length < 2;
  $('options').replaceChildren(
    ...[`speed ${s.uav.speed_m_per_s} m/s`, `one message every ${s.uav.message_period_s} s`].map((t) => {
      const e = document.createElement('span');
      e.textContent = t;
      return e;
    }),
  );
  if (['paper', 'demo'].includes(s.name)) {
    $('preset').value = s.name;
    $('bs').value = s.stations.length;
    $('seed').value = s.seed;
  }
  const geo = !!s.geo;
  $('basemap').disabled = !geo;
  $('tiles').disabled = !geo;
  if (geo && !$('tiles').value && s.tiles) $('tiles').value = s.tiles;
  for (const a of document.querySelectorAll('#dl-missions a')) a.setAttribute('aria-disabled', String(!geo));
  $('dl-note').textContent = geo ? '' : 'Mission files need a [geo] origin in the scenario.';
}

function renderDownloads() {
  $('dl-plan').setAttribute('aria-disabled', String(!state.plan));
}

// ---------------------------------------------------------------------------------------------
// Loading

async function loadScenario(view) {
  state.summary = view.summary;
  state.version = view.version;
  state.o = view.summary.mission.origin_m;
  state.d = view.summary.mission.destination_m;
  setDelta(view.summary.mission.delta);
  if (view.summary.limits.default_budget_ms) $('budget').value = view.summary.limits.default_budget_ms;
  $('budget').max = view.summary.limits.max_budget_ms;
  $('toml').value = view.toml;
  state.plan = null;
  renderSummary();
  await loadCoverage();
}

/** A new state of the same scenario (stations edited): keeps O, D and delta. */
async function updateScenario(view) {
  state.summary = view.summary;
  state.version = view.version;
  $('toml').value = view.toml;
  renderSummary();
  await loadCoverage();
}

async function loadCoverage() {
  state.coverage = await api('GET', '/api/coverage');
  computeView();
  buildLayer();
  renderStats();
  renderDownloads();
  draw();
}

function setDelta(delta) {
  $('delta').value = delta;
  $('delta-value').value = delta;
}

function currentDelta() {
  return Number($('delta-value').value);
}

// ---------------------------------------------------------------------------------------------
// Planning: one request at a time; a newer one supersedes (the server discards the older result)

let planning = null; // {controller, timer, started}

async function plan(trigger = 'button', releasedAt = performance.now()) {
  if (planning) planning.controller.abort();
  const controller = new AbortController();
  const mine = { controller, started: releasedAt };
  planning = mine;
  const stateEl = $('plan-state');
  stateEl.dataset.state = 'running';
  stateEl.textContent = '';
  mine.timer = setTimeout(() => {
    if (planning === mine) {
      stateEl.textContent = 'running…';
      $('cancel-button').hidden = false;
    }
  }, 500);
  const body = { origin_m: state.o, destination_m: state.d, delta: currentDelta(), budget_ms: Number($('budget').value) };
  try {
    const sent = performance.now();
    const result = await api('POST', '/api/plan', body, { signal: controller.signal });
    const answered = performance.now();
    if (planning !== mine) return;
    state.plan = result;
    state.o = result.origin_m;
    state.d = result.destination_m;
    renderStats();
    renderDownloads();
    draw();
    await new Promise((resolve) => requestAnimationFrame(() => resolve()));
    const drawn = performance.now();
    timings.push({
      trigger,
      seq: result.seq,
      server_ms: result.server_ms,
      solve_ms: result.stats.solve_ms,
      round_trip_ms: answered - sent,
      page_ms: (sent - releasedAt) + (drawn - answered) + (answered - sent - result.server_ms),
      release_to_drawn_ms: drawn - releasedAt,
    });
    stateEl.dataset.state = 'done';
    stateEl.dataset.seq = String(result.seq);
    stateEl.textContent = trigger === 'load' ? result.status : `${result.status}, drawn ${fmt(drawn - releasedAt, 0)} ms after the ${trigger === 'drag' ? 'release' : 'request'}`;
    message('');
  } catch (e) {
    if (planning !== mine) return; // superseded by a newer request of this page
    if (e.name === 'AbortError' || e.superseded) {
      stateEl.dataset.state = 'cancelled';
      stateEl.textContent = 'cancelled';
    } else {
      stateEl.dataset.state = 'error';
      stateEl.textContent = 'refused';
      message(e.message, true);
    }
  } finally {
    clearTimeout(mine.timer);
    if (planning === mine) {
      planning = null;
      $('cancel-button').hidden = true;
    }
  }
}

async function cancelPlan() {
  if (!planning) return;
  const p = planning;
  planning = null;
  p.controller.abort();
  clearTimeout(p.timer);
  $('cancel-button').hidden = true;
  $('plan-state').dataset.state = 'cancelled';
  $('plan-state').textContent = 'cancelled';
  try {
    await api('POST', '/api/plan/cancel', {});
  } catch (e) {
    message(e.message, true);
  }
}

// ---------------------------------------------------------------------------------------------
// Stations

async function editStations(edit) {
  message('recomputing the loss map…');
  try {
    const view = await api('POST', '/api/stations', edit);
    state.plan = null;
    await updateScenario(view);
    message('');
    await plan('stations');
  } catch (e) {
    message(e.message, true);
    draw();
  }
}

function nearestStation(px, py, maxPx = 12) {
  let best = null;
  state.summary.stations.forEach((s, i) => {
    const [x, y] = toPx(s.x_m, s.y_m);
    const d = Math.hypot(x - px, y - py);
    if (d <= maxPx && (!best || d < best.d)) best = { i, d };
  });
  return best ? best.i : null;
}

function nearMarker(px, py) {
  for (const kind of ['d', 'o']) {
    const [x, y] = toPx(...state[kind]);
    if (Math.hypot(x - px, y - py) <= 14) return kind;
  }
  return null;
}

// ---------------------------------------------------------------------------------------------
// The hover read-out: one request in flight, the newest point waits

let hoverBusy = false;
let hoverNext = null;

async function hoverAt(point) {
  if (hoverBusy) {
    hoverNext = point;
    return;
  }
  hoverBusy = true;
  try {
    const r = await api('GET', `/api/au?x_m=${point[0]}&y_m=${point[1]}`);
    state.hover = r;
    renderReadout(r);
    draw();
  } catch (e) {
    state.hover = null;
  } finally {
    hoverBusy = false;
    if (hoverNext) {
      const next = hoverNext;
      hoverNext = null;
      hoverAt(next);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Pointer

canvas.addEventListener('pointerdown', (ev) => {
  if (!state.view || ev.button !== 0) return;
  const [px, py] = pointer(ev);
  const at = toM(px, py);
  if (state.tool === 'od') {
    const kind = nearMarker(px, py);
    if (!kind) return;
    state.drag = { kind, at: state[kind] };
  } else if (state.tool === 'move') {
    const i = nearestStation(px, py);
    if (i === null) return;
    state.drag = { kind: 'station', index: i, at: [state.summary.stations[i].x_m, state.summary.stations[i].y_m] };
  } else if (state.tool === 'add') {
    if (inArea(at)) editStations({ action: 'add', x_m: at[0], y_m: at[1] });
    return;
  } else if (state.tool === 'remove') {
    const i = nearestStation(px, py);
    if (i !== null) editStations({ action: 'remove', index: i });
    return;
  }
  canvas.setPointerCapture(ev.pointerId);
  canvas.classList.add('grabbing');
});

canvas.addEventListener('pointermove', (ev) => {
  if (!state.view) return;
  const [px, py] = pointer(ev);
  const at = toM(px, py);
  if (state.drag) {
    state.drag.at = clampToArea(at);
    draw();
    return;
  }
  const grab = (state.tool === 'od' && nearMarker(px, py)) || ((state.tool === 'move' || state.tool === 'remove') && nearestStation(px, py) !== null);
  canvas.classList.toggle('grab', !!grab);
  if (inArea(at)) hoverAt(at);
});

canvas.addEventListener('pointerup', (ev) => {
  const drag = state.drag;
  if (!drag) return;
  const releasedAt = performance.now();
  state.drag = null;
  canvas.classList.remove('grabbing');
  if (drag.kind === 'station') {
    editStations({ action: 'move', index: drag.index, x_m: drag.at[0], y_m: drag.at[1] });
  } else {
    state[drag.kind] = drag.at;
    draw();
    plan('drag', releasedAt);
  }
});

canvas.addEventListener('pointerleave', () => {
  if (state.drag) return;
  state.hover = null;
  hoverNext = null;
  renderReadout(null);
  draw();
});

// ---------------------------------------------------------------------------------------------
// Controls

$('plan-button').addEventListener('click', () => plan('button'));
$('cancel-button').addEventListener('click', cancelPlan);
$('delta').addEventListener('input', () => ($('delta-value').value = $('delta').value));
$('delta').addEventListener('change', () => plan('delta'));
$('delta-value').addEventListener('change', () => {
  $('delta').value = $('delta-value').value;
  plan('delta');
});
$('value').addEventListener('change', () => {
  state.value = $('value').value;
  buildLayer();
  draw();
});
for (const r of document.querySelectorAll('input[name="tool"]')) {
  r.addEventListener('change', () => (state.tool = r.value));
}
$('basemap').addEventListener('change', () => {
  buildLayer();
  draw();
});
$('tiles').addEventListener('change', () => {
  buildLayer();
  draw();
});

async function replaceScenario(body) {
  message('loading the scenario…');
  try {
    await loadScenario(await api('POST', '/api/scenario', body));
    message('');
    await plan('load');
  } catch (e) {
    message(e.message, true);
  }
}

$('preset-button').addEventListener('click', () =>
  replaceScenario({ preset: $('preset').value, bs: Number($('bs').value), seed: Number($('seed').value) }),
);
$('toml-button').addEventListener('click', () => replaceScenario($('toml').value));
$('file').addEventListener('change', async () => {
  const f = $('file').files[0];
  if (f) replaceScenario(await f.text());
});

window.addEventListener('resize', () => {
  if (!state.coverage) return;
  computeView();
  buildLayer();
  draw();
});

// ---------------------------------------------------------------------------------------------
// Start

/** For benchmarks and tests: read-only views of the page's state. */
window.trackplan = {
  timings,
  state,
  /** Client (viewport) coordinates of a point in metres. */
  toClient(x, y) {
    const r = canvas.getBoundingClientRect();
    const [px, py] = toPx(x, y);
    return [r.left + px, r.top + py];
  },
};

(async () => {
  try {
    const t0 = performance.now();
    await loadScenario(await api('GET', '/api/scenario'));
    await plan('load', t0);
    window.trackplan.readyMs = performance.now();
    document.body.dataset.ready = '1';
  } catch (e) {
    message(e.message, true);
    document.body.dataset.ready = 'error';
  }
})();

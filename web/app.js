// The live view's page: snapshots pushed by the server (server-sent events, /events) drawn
// on canvases by the page itself. Snapshot fields: see common/experiment/live_view.h.
"use strict";

const colours = { 0: "#2b6cb0", 1: "#999999", 2: "#d9480f", none: "#bbbbbb" };
let updates = 0;
let selected = null;

function colour(verdict) { return verdict === null || verdict === undefined || verdict < 0 ? colours.none : colours[verdict]; }

// World -> canvas transform fitting everything drawn, north up, equal scales.
function fit(points, canvas, margin) {
  let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
  for (const [x, y, r] of points) {
    x0 = Math.min(x0, x - r); x1 = Math.max(x1, x + r); y0 = Math.min(y0, y - r); y1 = Math.max(y1, y + r);
  }
  if (!isFinite(x0)) { x0 = -500; x1 = 500; y0 = -500; y1 = 500; }
  const span = Math.max(x1 - x0, y1 - y0, 100);
  const scale = Math.min((canvas.width - 2 * margin) / span, (canvas.height - 2 * margin) / span);
  const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  return { scale, at: (x, y) => [canvas.width / 2 + (x - cx) * scale, canvas.height / 2 - (y - cy) * scale] };
}

function drawMap(s) {
  const canvas = document.getElementById("map");
  const g = canvas.getContext("2d");
  g.clearRect(0, 0, canvas.width, canvas.height);
  const pts = [];
  for (const a of s.aircraft) pts.push([a.x_m, a.y_m, 0]);
  for (const t of s.thermals.list) pts.push([t.x_m, t.y_m, t.radius_m]);
  for (const track of Object.values(s.tracks)) for (const [x, y] of track) pts.push([x, y, 0]);
  const view = fit(pts, canvas, 20);
  for (const t of s.thermals.list) {
    const [px, py] = view.at(t.x_m, t.y_m);
    g.beginPath();
    g.arc(px, py, Math.max(3, t.radius_m * view.scale), 0, 2 * Math.PI);
    g.fillStyle = t.peak_m_s > 0 ? `rgba(55,162,75,${Math.min(0.35, 0.08 * t.peak_m_s)})` : "rgba(43,108,176,0.08)";
    g.fill();
    g.strokeStyle = "#37a24b";
    g.stroke();
  }
  for (const track of Object.values(s.tracks)) {
    for (let i = 1; i < track.length; ++i) {
      const [ax, ay] = view.at(track[i - 1][0], track[i - 1][1]);
      const [bx, by] = view.at(track[i][0], track[i][1]);
      g.strokeStyle = colour(track[i][2]);
      g.lineWidth = 2;
      g.beginPath(); g.moveTo(ax, ay); g.lineTo(bx, by); g.stroke();
    }
  }
  for (const a of s.aircraft) {
    const [px, py] = view.at(a.x_m, a.y_m);
    g.fillStyle = colour(a.verdict);
    g.fillRect(px - 2, py - 2, 5, 5);
  }
}

function drawSeries(s) {
  const canvas = document.getElementById("series");
  const g = canvas.getContext("2d");
  g.clearRect(0, 0, canvas.width, canvas.height);
  const series = selected ? s.series[selected] || [] : [];
  canvas.dataset.points = series.length;
  if (series.length < 2) return;
  const t0 = series[0][0], t1 = series[series.length - 1][0];
  let wmax = 1;
  for (const p of series) wmax = Math.max(wmax, Math.abs(p[2]));
  const x = (t) => 30 + (t - t0) / Math.max(1e-9, t1 - t0) * (canvas.width - 40);
  const yOut = (v) => canvas.height / 2 - v * (canvas.height / 2 - 10);
  const yW = (v) => canvas.height / 2 - v / wmax * (canvas.height / 2 - 10);
  g.strokeStyle = "#ccd"; g.beginPath(); g.moveTo(30, canvas.height / 2); g.lineTo(canvas.width, canvas.height / 2); g.stroke();
  for (const [f, colourOf] of [[yOut, "#20324a"], [yW, "#37a24b"]]) {
    g.strokeStyle = colourOf; g.lineWidth = 1.5; g.beginPath();
    series.forEach((p, i) => { const v = colourOf === "#20324a" ? p[1] : p[2]; (i ? g.lineTo : g.moveTo).call(g, x(p[0]), f(v)); });
    g.stroke();
  }
  g.fillStyle = "#555"; g.font = "11px sans-serif";
  g.fillText(`${t0.toFixed(0)} s … ${t1.toFixed(0)} s; w ±${wmax.toFixed(1)} m/s`, 34, 12);
}

function render(s) {
  ++updates;
  document.getElementById("updates").textContent = updates;
  document.getElementById("aircraft-count").textContent = s.aircraft.length;
  document.getElementById("state-count").textContent = s.counts.states;
  document.getElementById("detection-count").textContent = s.counts.detections;
  document.getElementById("thermal-count").textContent = s.thermals.list.length;
  const select = document.getElementById("series-select");
  const ids = Object.keys(s.series);
  if (select.options.length !== ids.length) {
    select.innerHTML = ids.map((id) => `<option>${id}</option>`).join("");
    if (selected && ids.includes(selected)) select.value = selected;
  }
  selected = select.value || ids[0] || null;
  const list = document.getElementById("aircraft-list");
  list.innerHTML = "";
  for (const a of s.aircraft.slice(0, 200)) {
    const li = document.createElement("li");
    li.dataset.id = a.id; li.dataset.x = a.x_m.toFixed(1); li.dataset.y = a.y_m.toFixed(1);
    li.dataset.verdict = a.verdict === null ? "" : a.verdict;
    const out = a.output === null ? "–" : a.output.toFixed(3);
    const w = a.true_w_m_s === null ? "–" : a.true_w_m_s.toFixed(2);
    li.textContent = `${a.id}: (${a.x_m.toFixed(0)}, ${a.y_m.toFixed(0)}, ${a.z_m.toFixed(0)}) m, output ${out}, w ${w} m/s`;
    li.style.color = colour(a.verdict);
    list.appendChild(li);
  }
  const services = document.getElementById("service-list");
  services.innerHTML = s.services.map((v) => `<li>${v.role || "?"} ${v.name || v.instance}${v.alive ? "" : " (lost)"}</li>`).join("");
  const sweep = document.getElementById("sweep");
  if (s.sweep) {
    sweep.hidden = false;
    document.getElementById("sweep-progress").value = s.sweep.runs_total ? s.sweep.runs_done / s.sweep.runs_total : 0;
    document.getElementById("sweep-text").textContent =
      `${s.sweep.runs_done} / ${s.sweep.runs_total} runs, ${s.sweep.runs_per_s.toFixed(0)} runs/s, ${s.sweep.workers} workers` +
      (s.sweep.waiting_for ? `, waiting for the ${s.sweep.waiting_for}` : "") + (s.sweep.complete ? " (complete)" : "");
  }
  drawMap(s);
  drawSeries(s);
}

document.getElementById("series-select").addEventListener("change", (e) => { selected = e.target.value; });
const status = document.getElementById("status");
const events = new EventSource("/events");
events.addEventListener("open", () => { status.textContent = "live"; status.dataset.state = "live"; });
events.addEventListener("error", () => { status.textContent = "connection lost, retrying"; status.dataset.state = "lost"; });
events.addEventListener("snapshot", (e) => render(JSON.parse(e.data)));

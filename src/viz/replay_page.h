// The replay page's HTML, CSS and script (replay.cc fills in the data).
#ifndef FLEETRHC_SRC_VIZ_REPLAY_PAGE_H_
#define FLEETRHC_SRC_VIZ_REPLAY_PAGE_H_

namespace fleetrhc::internal {

// "@DATA@" is replaced by the run (a JS object literal), "@TITLE@" by the HTML-escaped title.
// With no plans and a single role the same page shows a worst case of psi.
inline constexpr const char* kReplayPage = R"PAGE(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>@TITLE@ - fleetrhc replay</title>
<style>
body{font:14px system-ui,sans-serif;margin:12px;color:#222}
#top{display:flex;gap:16px;flex-wrap:nowrap}
canvas{border:1px solid #ccc;background:#fff}
#controls{margin:8px 0;display:flex;gap:8px;align-items:center}
#time{width:480px}
#numbers td{padding:1px 8px 1px 0}
#vehicles label{display:inline-block;margin-right:10px}
#hover{min-height:1.4em;font-family:monospace}
</style></head><body>
<h2 id="title">@TITLE@</h2>
<div id="top">
 <canvas id="map" width="600" height="600"></canvas>
 <div>
  <table id="numbers"></table>
  <div id="vehicles"></div>
  <canvas id="sep" width="460" height="240"></canvas>
  <div id="hover"></div>
 </div>
</div>
<div id="controls"><button id="play">play</button>
 <input id="time" type="range" min="0" max="0" value="0" step="1">
 <span id="clock"></span></div>
<script>
"use strict";
const D = @DATA@;
const colors = ["#1f77b4","#ff7f0e","#2ca02c","#9467bd","#d62728","#8c564b","#e377c2","#7f7f7f","#bcbd22","#17becf"];
const color = i => colors[i % colors.length];
const nv = D.names.length, ns = D.times.length;
const shown = D.names.map(() => true);
const map = document.getElementById("map"), mc = map.getContext("2d");
const sep = document.getElementById("sep"), sc = sep.getContext("2d");
const slider = document.getElementById("time");
slider.max = String(ns - 1);
// The view: every position, S and the circle, with equal aspect.
let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
const grow = (x, y) => { x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y); };
D.x.forEach((xs, i) => xs.forEach((x, s) => grow(x, D.y[i][s])));
for (const c of [D.S, D.circle]) if (c) { grow(c[0] - c[2], c[1] - c[2]); grow(c[0] + c[2], c[1] + c[2]); }
const span = Math.max(x1 - x0, y1 - y0) * 1.06 || 1, cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
const px = x => (x - cx) / span * map.width + map.width / 2;
const py = y => map.height / 2 - (y - cy) / span * map.height;
const scale = map.width / span;
// The minimum separation between members at each sample (the curve of the right panel).
const minsep = D.times.map((t, s) => {
  let m = Infinity;
  for (let i = 0; i < nv; ++i) for (let j = i + 1; j < nv; ++j) {
    if (D.role[i][s] !== "m" || D.role[j][s] !== "m") continue;
    m = Math.min(m, Math.hypot(D.x[i][s] - D.x[j][s], D.y[i][s] - D.y[j][s]));
  }
  return m;
});
function planAt(t) {
  let k = -1;
  for (let q = 0; q < D.plan_t.length; ++q) if (D.plan_t[q] <= t + 1e-9) k = q;
  return k;
}
function circle(c, style, dash) {
  if (!c) return;
  mc.beginPath(); mc.setLineDash(dash); mc.strokeStyle = style;
  mc.arc(px(c[0]), py(c[1]), c[2] * scale, 0, 2 * Math.PI); mc.stroke(); mc.setLineDash([]);
}
function drawMap(s) {
  mc.clearRect(0, 0, map.width, map.height);
  circle(D.S, "#aaa", []);
  circle(D.circle, "#888", [8, 6]);
  const k = planAt(D.times[s]);
  for (let i = 0; i < nv; ++i) {
    if (!shown[i]) continue;
    mc.strokeStyle = color(i); mc.lineWidth = D.role[i][s] === "m" ? 2 : 1;
    mc.setLineDash(D.role[i][s] === "m" ? [] : [2, 3]);
    mc.beginPath();
    for (let q = 0; q <= s; ++q) q ? mc.lineTo(px(D.x[i][q]), py(D.y[i][q])) : mc.moveTo(px(D.x[i][0]), py(D.y[i][0]));
    mc.stroke(); mc.setLineDash([]);
    if (k >= 0 && D.plan[k][i].length) {
      mc.setLineDash([5, 4]); mc.lineWidth = 1; mc.beginPath();
      D.plan[k][i].forEach((p, q) => q ? mc.lineTo(px(p[0]), py(p[1])) : mc.moveTo(px(p[0]), py(p[1])));
      mc.stroke(); mc.setLineDash([]);
    }
    const X = px(D.x[i][s]), Y = py(D.y[i][s]), h = D.h[i][s];
    mc.fillStyle = color(i); mc.beginPath();
    mc.moveTo(X + 9 * Math.cos(h), Y - 9 * Math.sin(h));
    mc.lineTo(X + 6 * Math.cos(h + 2.5), Y - 6 * Math.sin(h + 2.5));
    mc.lineTo(X + 6 * Math.cos(h - 2.5), Y - 6 * Math.sin(h - 2.5));
    mc.closePath(); mc.fill();
    mc.fillStyle = "#222"; mc.fillText(D.names[i], X + 10, Y - 8);
  }
}
const finite = minsep.filter(Number.isFinite);
const smax = Math.max(D.rho_min * 2, ...finite.slice(0, 100000)) * 1.05 || 1;
const sx = t => 40 + (t / (D.times[ns - 1] || 1)) * (sep.width - 50);
const sy = d => sep.height - 25 - d / smax * (sep.height - 35);
function drawSep(s) {
  sc.clearRect(0, 0, sep.width, sep.height);
  sc.strokeStyle = "#999"; sc.strokeRect(40, 10, sep.width - 50, sep.height - 35);
  sc.fillStyle = "#222"; sc.fillText("min separation of members [m]", 45, 22);
  sc.fillText("0", 28, sy(0) + 4); sc.fillText(smax.toFixed(0), 8, sy(smax) + 10);
  sc.fillText("t [s]", sep.width - 40, sep.height - 6);
  sc.strokeStyle = "#d62728"; sc.setLineDash([4, 3]); sc.beginPath();
  sc.moveTo(40, sy(D.rho_min)); sc.lineTo(sep.width - 10, sy(D.rho_min)); sc.stroke(); sc.setLineDash([]);
  sc.fillStyle = "#d62728"; sc.fillText("rho_min = " + D.rho_min + " m", sep.width - 120, sy(D.rho_min) - 4);
  sc.strokeStyle = "#1f77b4"; sc.beginPath(); let on = false;
  for (let q = 0; q < ns; ++q) {
    if (!Number.isFinite(minsep[q])) { on = false; continue; }
    on ? sc.lineTo(sx(D.times[q]), sy(minsep[q])) : sc.moveTo(sx(D.times[q]), sy(minsep[q]));
    on = true;
  }
  sc.stroke();
  sc.strokeStyle = "#222"; sc.beginPath(); sc.moveTo(sx(D.times[s]), 10); sc.lineTo(sx(D.times[s]), sep.height - 25); sc.stroke();
}
function show(s) {
  slider.value = String(s);
  drawMap(s); drawSep(s);
  document.getElementById("clock").textContent = "t = " + D.times[s].toFixed(1) + " s, min separation " +
    (Number.isFinite(minsep[s]) ? minsep[s].toFixed(3) + " m" : "-");
}
// The run's headline numbers, as its JSON document has them.
const rows = Object.entries(D.numbers);
document.getElementById("numbers").innerHTML = rows.map(([k, v]) =>
  `<tr><td>${k}</td><td id="n_${k}">${v === null || v === undefined ? "-" : v}</td></tr>`).join("");
document.getElementById("vehicles").innerHTML = D.names.map((n, i) =>
  `<label style="color:${color(i)}"><input type="checkbox" checked data-i="${i}"> ${n}</label>`).join("");
document.querySelectorAll("#vehicles input").forEach(b => b.addEventListener("change", e => {
  shown[+e.target.dataset.i] = e.target.checked; show(+slider.value);
}));
slider.addEventListener("input", () => show(+slider.value));
let timer = null;
document.getElementById("play").addEventListener("click", e => {
  if (timer) { clearInterval(timer); timer = null; e.target.textContent = "play"; return; }
  e.target.textContent = "pause";
  timer = setInterval(() => { const s = +slider.value; s + 1 < ns ? show(s + 1) : (clearInterval(timer), timer = null, e.target.textContent = "play"); }, 40);
});
map.addEventListener("mousemove", e => {
  const r = map.getBoundingClientRect(), s = +slider.value;
  let best = -1, bd = 15;
  for (let i = 0; i < nv; ++i) {
    if (!shown[i]) continue;
    const d = Math.hypot(px(D.x[i][s]) - (e.clientX - r.left), py(D.y[i][s]) - (e.clientY - r.top));
    if (d < bd) { bd = d; best = i; }
  }
  document.getElementById("hover").textContent = best < 0 ? "" :
    `${D.names[best]} (${D.role[best][s] === "m" ? "member" : D.role[best][s] === "o" ? "outsider" : "manual"}): ` +
    `x = ${D.x[best][s].toFixed(2)} m, y = ${D.y[best][s].toFixed(2)} m, heading = ${(D.h[best][s] * 180 / Math.PI).toFixed(1)} deg`;
});
show(ns - 1);
// For tests in a headless browser: what was drawn, and whether moving the slider changes it.
function inked(c) {
  const p = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
  let n = 0;
  for (let q = 3; q < p.length; q += 4) n += p[q] > 0 ? 1 : 0;
  return n;
}
const last = map.toDataURL();
show(0);
const first = map.toDataURL();
show(ns - 1);
document.body.dataset.inkedPixels = String(inked(map));
document.body.dataset.vehicles = String(document.querySelectorAll("#vehicles input").length);
document.body.dataset.sliderMoves = String(first !== last);
document.body.dataset.ready = "1";
</script></body></html>
)PAGE";

}  // namespace fleetrhc::internal

#endif  // FLEETRHC_SRC_VIZ_REPLAY_PAGE_H_

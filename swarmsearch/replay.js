// The replay page of a swarmsearch run (swarmsearch/replay.py writes it; docs/replay.md).
// It reads the JSON in #run-data and draws on a canvas; it loads nothing and sends nothing.
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("run-data").textContent);
  const W = D.world, G = D.grid, M = D.meta, T = D.t;
  const N = W.labels.length, K = W.targets.length, S = T.length;
  const duration = T[S - 1] - T[0];
  const TAB10 = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#d62728"];
  const kinds = [...new Set(W.labels)];
  const groupColour = n => TAB10[kinds.indexOf(W.labels[n]) % 10];
  const EVENT_COLOUR = { found: "#d62728", known: "#ff9896", all_known: "#8b0000", search_start: "#ff7f0e",
    search_end: "#ffbb78", sensed: "#1f77b4", absorbed: "#17becf" };
  const EVENT_NAME = { found: "found", known: "known by a robot", all_known: "known by all", search_start: "search starts",
    search_end: "search ends", sensed: "sensed", absorbed: "field entered" };
  // robots are drawn in colours no other layer uses: fill by how many found targets the robot knows
  const KNOW0 = [30, 60, 220], KNOW1 = [230, 0, 200];

  const el = (tag, attrs, html) => { const e = document.createElement(tag); Object.assign(e, attrs || {}); if (html !== undefined) e.innerHTML = html; return e; };
  const esc = s => String(s).replace(/[&<>"]/g, c => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" }[c]));

  // ------------------------------------------------------------------ layout
  const header = el("header");
  header.appendChild(el("h1", {}, esc(M.scenario) + " <small style='font-weight:normal;color:#666'>seed " + esc(M.seed) +
    ", " + N + " robot" + (N > 1 ? "s" : "") + ", " + esc(M.duration) + " s simulated" + (M.n_envs > 1 ? ", " + M.n_envs + " envs" : "") + "</small>"));
  header.appendChild(el("p", {}, esc(M.description)));
  document.body.appendChild(header);
  const main = el("main"); document.body.appendChild(main);
  const stage = el("div", { id: "stage" }); main.appendChild(stage);
  const [bx0, by0, bx1, by1] = W.bounds;
  const PX = 720, PAD = 14;
  const scale = Math.min((PX - 2 * PAD) / (bx1 - bx0), (PX - 2 * PAD) / (by1 - by0));
  const cw = Math.round((bx1 - bx0) * scale + 2 * PAD), ch = Math.round((by1 - by0) * scale + 2 * PAD);
  const canvas = el("canvas", { id: "view", width: cw, height: ch }); stage.appendChild(canvas);
  const tip = el("div", { id: "tip" }); stage.appendChild(tip);
  const ctx = canvas.getContext("2d");
  const px = x => PAD + (x - bx0) * scale, py = y => ch - PAD - (y - by0) * scale;

  const side = el("div", { id: "side" }); main.appendChild(side);
  const box = (title) => { const b = el("div", { className: "box" }); b.appendChild(el("h2", {}, title)); side.appendChild(b); return b; };
  const cbox = box("Playback");
  const controls = el("div", { id: "controls" }); cbox.appendChild(controls);
  const play = el("button", { id: "play", type: "button" }, "Play"); controls.appendChild(play);
  const speedSel = el("select", { id: "speed", title: "simulated seconds per second" });
  const speeds = [0.5, 1, 2, 5, 10, 20, 50, 100];
  let best = speeds[0];
  for (const s of speeds) { speedSel.appendChild(el("option", { value: s }, s + "×")); if (duration / s >= 20) best = s; }
  speedSel.value = best; controls.appendChild(el("label", {}, "speed ")).appendChild(speedSel);
  let envSel = null;
  if (D.envs.length > 1) {
    envSel = el("select", { id: "env" });
    D.envs.forEach((_, e) => envSel.appendChild(el("option", { value: e }, "env " + e)));
    controls.appendChild(el("label", {}, "env ")).appendChild(envSel);
    if (M.n_envs > D.envs.length) controls.appendChild(el("span", {}, "(first " + D.envs.length + " of " + M.n_envs + ")"));
  }
  const clock = el("span", { id: "clock" }); controls.appendChild(clock);
  const scrub = el("input", { id: "scrub", type: "range", min: T[0], max: T[S - 1], step: "any", value: T[0] });
  cbox.appendChild(scrub);
  const timeline = el("canvas", { id: "timeline", width: 480, height: 46, title: "events: click to go there" });
  cbox.appendChild(timeline);

  const lbox = box("Layers");
  const layers = el("div", { id: "layers" }); lbox.appendChild(layers);
  const LAYERS = [["coverage", "covered ground"], ["paths", "recent paths"], ["links", "radio links"], ["targets", "targets"],
    ["fields", "VDP fields"], ["robots", "robots"], ["patrol", "patrol points"]];
  const show = {};
  for (const [key, name] of LAYERS) {
    if (key === "links" && !(W.comms_range > 0)) continue;
    if (key === "targets" && !K) continue;
    if (key === "fields" && !K && !W.vdp.length) continue;
    if (key === "patrol" && !W.patrol) continue;
    show[key] = true;
    const cb = el("input", { type: "checkbox", checked: true, id: "layer-" + key });
    cb.addEventListener("change", () => { show[key] = cb.checked; draw(); });
    const lab = el("label"); lab.appendChild(cb); lab.appendChild(document.createTextNode(" " + name)); layers.appendChild(lab);
  }
  const tailSel = el("select", { id: "tail" });
  for (const s of [5, 10, 20, 60, 1e9]) tailSel.appendChild(el("option", { value: s }, s > 1e8 ? "all" : s + " s"));
  tailSel.value = 20; tailSel.addEventListener("change", () => draw());
  layers.appendChild(el("label", {}, "path length ")).appendChild(tailSel);

  const gbox = box("Legend");
  const legend = el("div", { id: "legend" }); gbox.appendChild(legend);
  const rgb = c => "rgb(" + c.join(",") + ")";
  const leg = (style, text) => legend.appendChild(el("div", {}, "<i style='" + style + "'></i>" + esc(text)));
  for (const k of kinds) leg("background:" + TAB10[kinds.indexOf(k) % 10] + ";height:3px", k + " path (" + W.labels.filter(l => l === k).length + ")");
  leg("background:" + rgb(KNOW0) + ";border-radius:50%;width:10px", K ? "robot that knows no found target" : "robot");
  if (K) leg("background:" + rgb(KNOW1) + ";border-radius:50%;width:10px", "robot that knows every target found so far");
  if (W.comms_range > 0) leg("background:#9467bd;height:2px", "radio link (within " + W.comms_range + " m)");
  leg("background:rgb(197,230,197)", "ground covered so far (sensor footprint)");
  leg("background:#555", "wall or obstacle");
  if (K) leg("border:2px dashed #d62728;background:none;width:12px;height:12px;border-radius:50%", "target (dashed: hidden, filled: found)");
  if (K && W.search_radius > 0) leg("border:1px dashed #ff7f0e;background:none;width:12px;height:12px;border-radius:50%", "search circle round a found target");
  if (W.vdp.length) leg("background:#1f77b4;border-radius:50%;width:12px", "VDP obstacle");
  if (K || W.vdp.length) leg("border:1px dotted #1f77b4;background:none;width:12px;height:12px;border-radius:50%", "VDP field (influence radius)");

  const sbox = box("Now");
  const status = el("div", { id: "status" }); sbox.appendChild(status);
  const ebox = box("Events");
  const escroll = el("div", { id: "events-scroll" }); ebox.appendChild(escroll);
  const etable = el("table", { id: "events" }); escroll.appendChild(etable);

  // ------------------------------------------------------------------ state
  let env = 0, now = T[0], playing = false, last = null;
  const E = () => D.envs[env];
  const sampleAt = t => { let lo = 0, hi = S - 1; if (t >= T[hi]) return hi; while (lo < hi) { const m = (lo + hi + 1) >> 1; if (T[m] <= t) lo = m; else hi = m - 1; } return lo; };
  const pos = (s, n) => { const p = E().pos, i = (s * N + n) * 2; return [p[i], p[i + 1]]; };
  const free = G.free;
  let coverFrame = null;  // per cell: frame of first cover, or -1
  function prepareEnv() {
    coverFrame = new Int32Array(G.nx * G.ny).fill(-1);
    for (const [c, f] of E().cover) coverFrame[c] = f;
    etable.innerHTML = "";
    E().events.forEach((ev, i) => {
      const tr = el("tr", {}, "<td>" + ev.t.toFixed(1) + " s</td><td><span class='k' style='background:" + (EVENT_COLOUR[ev.kind] || "#555") + "'></span>" + esc(ev.text) + "</td>");
      tr.dataset.i = i; tr.addEventListener("click", () => seek(ev.t)); etable.appendChild(tr);
    });
    if (!E().events.length) etable.appendChild(el("tr", {}, "<td>no events</td>"));
  }
  function knows(n, s) {  // targets robot n knows at sample s
    const out = [], kt = E().known_time, t = T[s];
    for (let k = 0; k < K; k++) {
      const ft = E().found_time[k];
      if (kt ? (kt[n][k] !== null && kt[n][k] <= t) : (ft !== null && ft <= t)) out.push(k);
    }
    return out;
  }
  const foundBy = (k, t) => { const ft = E().found_time[k]; return ft !== null && ft <= t; };
  function robotColour(n, s) {
    const nf = W.targets.filter((_, k) => foundBy(k, T[s])).length;
    const f = nf ? knows(n, s).length / nf : 0;
    return KNOW0.map((a, i) => Math.round(a + (KNOW1[i] - a) * f));
  }
  function targetAt(k, s) {
    const tr = E().tracks[k]; return tr ? [tr[2 * s], tr[2 * s + 1]] : [W.targets[k].x, W.targets[k].y];
  }

  // ------------------------------------------------------------------ drawing
  function circle(x, y, r) { ctx.beginPath(); ctx.arc(px(x), py(y), Math.max(r * scale, 0.5), 0, 2 * Math.PI); }
  function poly(pts) { ctx.beginPath(); pts.forEach(([x, y], i) => i ? ctx.lineTo(px(x), py(y)) : ctx.moveTo(px(x), py(y))); ctx.closePath(); }
  function draw() {
    const s = sampleAt(now), t = T[s];
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, cw, ch);
    // free space and covered ground
    for (let j = 0; j < G.ny; j++) for (let i = 0; i < G.nx; i++) {
      const c = j * G.nx + i;
      if (free[c] !== "1" || !show.coverage || coverFrame[c] < 0 || coverFrame[c] > s) continue;
      const x = Math.floor(px(G.origin[0] + i * G.cell)), y = Math.floor(py(G.origin[1] + (j + 1) * G.cell));
      ctx.fillStyle = "rgb(197,230,197)";
      ctx.fillRect(x, y, Math.floor(px(G.origin[0] + (i + 1) * G.cell)) - x, Math.floor(py(G.origin[1] + j * G.cell)) - y);
    }
    // walls and obstacles
    ctx.lineWidth = 2; ctx.strokeStyle = "#222";
    if (W.boundary) { poly(W.boundary); ctx.stroke(); }
    ctx.fillStyle = "#555";
    for (const o of W.obstacles) { poly(o); ctx.fill(); ctx.lineWidth = 1; ctx.stroke(); }
    for (const [x, y, r] of W.circles) { circle(x, y, r); ctx.fill(); ctx.lineWidth = 1; ctx.stroke(); }
    // patrol points
    if (show.patrol && W.patrol) {
      ctx.strokeStyle = "#444"; ctx.fillStyle = "#ffd700";
      const r = typeof W.patrol.radius === "number" ? W.patrol.radius : 0;
      for (const [x, y] of W.patrol.points) {
        ctx.fillRect(px(x) - 3, py(y) - 3, 6, 6);
        if (r && W.patrol.points.length < 200) { circle(x, y, r); ctx.setLineDash([3, 3]); ctx.lineWidth = 0.7; ctx.stroke(); ctx.setLineDash([]); }
      }
    }
    // VDP obstacles and fields
    for (const o of W.vdp) {
      ctx.fillStyle = "rgba(31,119,180,0.85)"; circle(o.x, o.y, o.r); ctx.fill();
      if (show.fields) { circle(o.x, o.y, o.influence); ctx.setLineDash([2, 3]); ctx.strokeStyle = "#1f77b4"; ctx.lineWidth = 1; ctx.stroke(); ctx.setLineDash([]); }
    }
    // targets: tracks, discs, fields, search circles
    if (show.targets) {
      const tail = +tailSel.value, s0 = sampleAt(t - tail);
      for (let k = 0; k < K; k++) {
        const tg = W.targets[k], [x, y] = targetAt(k, s), found = foundBy(k, t);
        const tr = E().tracks[k];
        if (tr) {
          ctx.beginPath(); for (let q = s0; q <= s; q++) { const X = px(tr[2 * q]), Y = py(tr[2 * q + 1]); q === s0 ? ctx.moveTo(X, Y) : ctx.lineTo(X, Y); }
          ctx.strokeStyle = "rgba(214,39,40,0.7)"; ctx.setLineDash([4, 3]); ctx.lineWidth = 1; ctx.stroke(); ctx.setLineDash([]);
        }
        if (show.fields) { circle(x, y, tg.influence); ctx.setLineDash([2, 3]); ctx.strokeStyle = "#1f77b4"; ctx.lineWidth = 0.8; ctx.stroke(); ctx.setLineDash([]); }
        circle(x, y, Math.max(tg.r, 0.3 / 1)); ctx.lineWidth = 2; ctx.strokeStyle = "#d62728";
        if (found) { ctx.fillStyle = "rgba(214,39,40,0.85)"; ctx.fill(); ctx.stroke(); }
        else { if (tg.hidden) ctx.setLineDash([4, 3]); ctx.stroke(); ctx.setLineDash([]); }
        if (found && W.search_radius > 0) {
          const at = E().found_at[k] || [tg.x, tg.y];
          circle(at[0], at[1], W.search_radius); ctx.strokeStyle = "#ff7f0e"; ctx.lineWidth = 1; ctx.setLineDash([6, 3, 1, 3]); ctx.stroke(); ctx.setLineDash([]);
        }
        ctx.fillStyle = "#8b0000"; ctx.font = "11px sans-serif"; ctx.textAlign = "center";
        ctx.fillText("T" + k, px(x), py(y) - Math.max(tg.r * scale, 4) - 4);
      }
    }
    // robots' recent paths
    if (show.paths) {
      const s0 = sampleAt(t - +tailSel.value);
      for (let n = 0; n < N; n++) {
        ctx.beginPath();
        for (let q = s0; q <= s; q++) { const [x, y] = pos(q, n); q === s0 ? ctx.moveTo(px(x), py(y)) : ctx.lineTo(px(x), py(y)); }
        ctx.strokeStyle = groupColour(n); ctx.lineWidth = 1.3; ctx.globalAlpha = 0.85; ctx.stroke(); ctx.globalAlpha = 1;
      }
    }
    // radio links
    if (show.links && W.comms_range > 0 && N <= 256) {
      ctx.strokeStyle = "rgba(148,103,189,0.75)"; ctx.lineWidth = 1;
      const r2 = W.comms_range * W.comms_range;
      for (let a = 0; a < N; a++) for (let b = a + 1; b < N; b++) {
        const [xa, ya] = pos(s, a), [xb, yb] = pos(s, b);
        if ((xa - xb) ** 2 + (ya - yb) ** 2 <= r2) { ctx.beginPath(); ctx.moveTo(px(xa), py(ya)); ctx.lineTo(px(xb), py(yb)); ctx.stroke(); }
      }
    }
    // robots: a disc in the knowledge colour, a ring in the group colour, a heading tick
    if (show.robots) {
      for (let n = 0; n < N; n++) {
        const [x, y] = pos(s, n), hd = E().head[s * N + n], X = px(x), Y = py(y);
        ctx.beginPath(); ctx.arc(X, Y, 7, 0, 2 * Math.PI); ctx.fillStyle = groupColour(n); ctx.fill();
        ctx.beginPath(); ctx.arc(X, Y, 5, 0, 2 * Math.PI); ctx.fillStyle = rgb(robotColour(n, s)); ctx.fill();
        ctx.beginPath(); ctx.moveTo(X + 7 * Math.cos(hd), Y - 7 * Math.sin(hd)); ctx.lineTo(X + 12 * Math.cos(hd), Y - 12 * Math.sin(hd));
        ctx.strokeStyle = "#000"; ctx.lineWidth = 1.5; ctx.stroke();
      }
    }
    drawTimeline(t);
    updateText(s);
  }
  function drawTimeline(t) {
    const tc = timeline.getContext("2d"), w = timeline.width = timeline.clientWidth || 480, hh = timeline.height;
    tc.clearRect(0, 0, w, hh);
    tc.fillStyle = "#f0f0f0"; tc.fillRect(0, 14, w, hh - 14);
    const tx = v => 4 + (v - T[0]) / Math.max(duration, 1e-9) * (w - 8);
    const rows = { sensed: 0, absorbed: 0, found: 1, known: 2, all_known: 1, search_start: 3, search_end: 3 };
    for (const ev of E().events) {
      tc.fillStyle = EVENT_COLOUR[ev.kind] || "#555";
      tc.fillRect(tx(ev.t) - 1, 15 + (rows[ev.kind] || 0) * 8, ev.kind === "found" || ev.kind === "all_known" ? 3 : 2, 7);
    }
    tc.fillStyle = "#000"; tc.fillRect(tx(t) - 1, 12, 2, hh - 12);
    tc.font = "10px sans-serif"; tc.fillStyle = "#555"; tc.textAlign = "left";
    tc.fillText("sensed · found · known · search", 4, 10); tc.textAlign = "right"; tc.fillText(duration.toFixed(0) + " s", w - 4, 10);
  }
  function updateText(s) {
    const t = T[s], ev = E();
    clock.textContent = "t = " + now.toFixed(1) + " s / " + T[S - 1].toFixed(0) + " s";
    const nf = W.targets.filter((_, k) => foundBy(k, t)).length;
    let txt = "coverage " + (100 * ev.cov[s]).toFixed(1) + " %";
    if (K) {
      const allKnow = nf ? [...Array(N).keys()].filter(n => knows(n, s).length === nf).length : 0;
      txt += "\ntargets found " + nf + "/" + K + (nf ? "; robots that know every one found: " + allKnow + "/" + N : "");
    }
    if (ev.bounces) txt += "\nbounces over the run: " + ev.bounces.total + (Object.keys(ev.bounces.by_wall || {}).length > 1 ?
      " (" + Object.entries(ev.bounces.by_wall).filter(([, v]) => v).map(([k, v]) => k + " " + v).join(", ") + ")" : "");
    if (ev.patrol) txt += "\npatrol: idleness mean " + (ev.patrol.idleness_mean ?? "–") + " s, worst " + (ev.patrol.idleness_worst ?? "–") + " s";
    for (const r of ev.intruders || []) txt += "\nintruders (" + r.strategy + ", dwell " + r.dwell + " s): detected " + r.detected + "/" + r.attempts;
    if (M.stride > 1) txt += "\n(every " + M.stride + "th recorded sample shown, " + S + " of " + M.samples + ")";
    status.textContent = txt;
    for (const tr of etable.rows) if (tr.dataset.i !== undefined) tr.classList.toggle("past", ev.events[+tr.dataset.i].t <= now);
    scrub.value = now;
  }

  // ------------------------------------------------------------------ interaction
  function seek(t) { now = Math.min(Math.max(+t, T[0]), T[S - 1]); draw(); return now; }
  function setPlaying(p) { if (p && now >= T[S - 1]) seek(T[0]); playing = p; play.textContent = playing ? "Pause" : "Play"; last = null; if (playing) requestAnimationFrame(tick); }
  function tick(ts) {
    if (!playing) return;
    if (last !== null) { now = Math.min(now + (ts - last) / 1000 * +speedSel.value, T[S - 1]); draw(); }
    last = ts;
    if (now >= T[S - 1]) { setPlaying(false); return; }
    requestAnimationFrame(tick);
  }
  play.addEventListener("click", () => setPlaying(!playing));
  scrub.addEventListener("input", () => seek(+scrub.value));
  timeline.addEventListener("click", e => { const r = timeline.getBoundingClientRect(); seek(T[0] + (e.clientX - r.left - 4) / (r.width - 8) * duration); });
  if (envSel) envSel.addEventListener("change", () => { env = +envSel.value; prepareEnv(); draw(); });
  document.addEventListener("keydown", e => { if (e.key === " " && e.target.tagName !== "SELECT") { e.preventDefault(); setPlaying(!playing); } });
  canvas.addEventListener("mousemove", e => {
    const r = canvas.getBoundingClientRect(), mx = (e.clientX - r.left) * cw / r.width, my = (e.clientY - r.top) * ch / r.height;
    const s = sampleAt(now); let bestN = -1, bd = 100;
    for (let n = 0; n < N; n++) { const [x, y] = pos(s, n), d = (px(x) - mx) ** 2 + (py(y) - my) ** 2; if (d < bd) { bd = d; bestN = n; } }
    if (bestN < 0 || !show.robots) { tip.style.display = "none"; return; }
    const [x, y] = pos(s, bestN), hd = E().head[s * N + bestN], kn = knows(bestN, s);
    tip.textContent = "robot " + bestN + " (" + W.labels[bestN] + ")\nat (" + x.toFixed(2) + ", " + y.toFixed(2) + ") m\nheading " +
      (((hd * 180 / Math.PI) % 360 + 360) % 360).toFixed(0) + "°\n" + (K ? "knows " + (kn.length ? kn.map(k => "T" + k).join(", ") : "no target") +
      (E().known_time ? "" : " (from the finds: who knew is not in this run's files)") : "no targets");
    tip.style.display = "block"; tip.style.left = (px(x) * r.width / cw + 12) + "px"; tip.style.top = (py(y) * r.height / ch + 12) + "px";
  });
  canvas.addEventListener("mouseleave", () => { tip.style.display = "none"; });

  prepareEnv();
  draw();
  window.swarmsearch = {
    seek, time: () => now, duration, start: T[0], ready: true,
    play: () => setPlaying(true), pause: () => setPlaying(false), playing: () => playing,
    setEnv: e => { env = +e; if (envSel) envSel.value = e; prepareEnv(); draw(); },
    // world [m] -> canvas pixel (the canvas is drawn at one canvas pixel per CSS pixel)
    toPixel: (x, y) => [px(x), py(y)],
    robotColour: n => robotColour(n, sampleAt(now)),
    sample: () => sampleAt(now), data: D,
  };
})();

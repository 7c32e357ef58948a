// chutesim explore: the page. Controls -> POST /api/fly -> SVG plots drawn here (no library).
"use strict";
(function () {
  // The plots (which channels, titles) come from /api/config, how every quantity is shown
  // (words, unit, scale, decimals) from /api/display: chutesim.presentation, as everywhere.
  let PLOTS = [];
  const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e"];
  const W = 480, H = 250, ML = 56, MR = 12, MT = 16, MB = 36;
  // State, visible to tests and benches as window.chutesimExplore.
  const S = {
    config: null, display: null, params: [], values: {}, model: null,
    current: null, baseline: null, baselineValues: {}, overlay: false,
    inflight: false, pending: null, flights: 0, errors: 0, latencies: [], lastError: null,
  };
  window.chutesimExplore = S;

  const $ = (id) => document.getElementById(id);
  const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" }[c]));

  function f32(b64) {
    const bin = atob(b64);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    return new Float32Array(bytes.buffer);
  }

  function decode(flight) {
    const ch = {};
    for (const [name, b64] of Object.entries(flight.channels)) ch[name] = f32(b64);
    return Object.assign({}, flight, { t: f32(flight.t_s), ch: ch });
  }

  function fmt(v, digits) {
    if (v === null || v === undefined || !isFinite(v)) return "\u2013";
    const a = Math.abs(v);
    let s;
    if (digits !== undefined) s = v.toFixed(digits);
    else if (a >= 1e9) s = v.toExponential(3);
    else if (a >= 1e4) s = v.toFixed(0);
    else if (a >= 100) s = v.toFixed(1);
    else if (a >= 1) s = v.toFixed(3);
    else s = v.toPrecision(4);
    return /^-0(\.0*)?$/.test(s) ? s.slice(1) : s;
  }

  // How a channel / an output is shown (an undeclared name: as is).
  function shownAs(kind, name) {
    const d = S.display[kind][name];
    return d || { label: name, unit: "", scale: 1, decimals: null, axis_label: name };
  }
  const chD = (name) => shownAs("channels", name);
  const outD = (name) => shownAs("outputs", name);
  // A value (SI, or null) in its display unit, to its declared decimals.
  function show(d, v) {
    return fmt(v === null || v === undefined ? v : v * d.scale, d.decimals === null ? undefined : d.decimals);
  }
  // A difference (SI) as shown, with its sign, and its class (up, down or none).
  function showDelta(d, a, b) {
    if (a === null || a === undefined || b === null || b === undefined) return ["", "\u2013"];
    const v = (a - b) * d.scale;
    const text = show({ scale: 1, decimals: d.decimals }, v);
    const zero = Number(text) === 0;
    return [zero ? "" : v > 0 ? "up" : "down", (v > 0 && !zero ? "+" : "") + text];
  }
  const unitsOf = (names) => Array.from(new Set(names.map((c) => chD(c).unit))).join(", ");

  // A plot of /api/config as drawn: its axis labels and each curve's words, unit and scale.
  function plotSpec(p) {
    const series = p.series.map((ch) => {
      const d = chD(ch);
      return { ch: ch, label: p.x ? p.legend : d.label, scale: d.scale, unit: d.unit, decimals: d.decimals };
    });
    return {
      id: p.id, title: p.title, x: p.x, xy: !!p.x, series: series, floor: p.floor,
      canopy: !!p.canopy,
      xlabel: p.x ? chD(p.x).axis_label : S.display.time.axis_label,
      ylabel: p.series.length === 1 ? chD(p.series[0]).axis_label : unitsOf(p.series),
    };
  }

  // -- axes -------------------------------------------------------------------------------
  function niceStep(span, n) {
    const raw = span / n;
    const p = Math.pow(10, Math.floor(Math.log10(raw)));
    const m = raw / p;
    return (m < 1.5 ? 1 : m < 3 ? 2 : m < 7 ? 5 : 10) * p;
  }

  function axisRange(lo, hi, n) {
    if (!isFinite(lo) || !isFinite(hi)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-9 * Math.max(1, Math.abs(lo), Math.abs(hi))) {
      const d = Math.max(1, Math.abs(lo) * 0.1);
      lo -= d; hi += d;
    }
    const step = niceStep(hi - lo, n);
    lo = Math.floor(lo / step + 1e-9) * step;
    hi = Math.ceil(hi / step - 1e-9) * step;
    const ticks = [];
    for (let v = lo; v <= hi + step * 1e-6; v += step) ticks.push(Math.abs(v) < step * 1e-6 ? 0 : v);
    const digits = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
    return { lo: lo, hi: hi, ticks: ticks, digits: Math.min(digits, 6) };
  }

  // Which canopy each sample belongs to, from the events (a line stretch attaches one, a
  // release:<stage> cuts it away): seg[i] counts the changes before sample i, on[i] is 1
  // while one is attached. The core records a change's instant more than once (the states
  // in between, with no canopy or the old one's end): only the last of them is drawn.
  function canopyStages(flight) {
    if (flight.__canopy) return flight.__canopy;
    const t = flight.t, n = t.length;
    const changes = flight.events.filter((e) => /^(line_stretch|release):/.test(e.kind))
      .map((e) => ({ t: Math.fround(e.t_s), on: e.kind.startsWith("line_stretch") }));
    const seg = new Int32Array(n), on = new Uint8Array(n);
    let k = 0, state = false;
    for (let i = 0; i < n; i++) {
      const twice = i + 1 < n && t[i + 1] === t[i];
      while (k < changes.length && (changes[k].t < t[i] || (changes[k].t === t[i] && !twice))) {
        state = changes[k].on; k += 1;
      }
      const between = twice && k < changes.length && changes[k].t === t[i];
      seg[i] = k; on[i] = state && !between ? 1 : 0;
    }
    flight.__canopy = { seg: seg, on: on };
    return flight.__canopy;
  }

  function seriesData(flight, spec, s) {
    let y = flight.ch[s.ch];
    if (!y) return null;
    const x = spec.xy ? flight.ch[spec.x] : flight.t;
    const k = s.scale || 1;
    if (!spec.canopy) return { x: x, y: y, k: k };
    // No canopy attached: nothing to draw (the core gives 0); no line joins two canopies.
    const st = canopyStages(flight);
    y = Float32Array.from(y, (v, i) => (st.on[i] ? v : NaN));
    return { x: x, y: y, k: k, seg: st.seg };
  }

  function extent(list) {
    let xlo = Infinity, xhi = -Infinity, ylo = Infinity, yhi = -Infinity;
    for (const d of list) {
      for (let i = 0; i < d.y.length; i++) {
        const xv = d.x[i], yv = d.y[i] * d.k;
        if (!isFinite(xv) || !isFinite(yv)) continue;
        if (xv < xlo) xlo = xv; if (xv > xhi) xhi = xv;
        if (yv < ylo) ylo = yv; if (yv > yhi) yhi = yv;
      }
    }
    return [xlo, xhi, ylo, yhi];
  }

  // One curve on a canvas, at most four points per device-pixel column (the first, lowest,
  // highest and last of each run of points in one column: what the eye sees of them, so peaks
  // stay exact). X and Y map data to canvas pixels.
  function strokeCurve(ctx, d, X, Y) {
    let pen = false, col = NaN, n = 0;
    let fx = 0, fy = 0, lx = 0, ly = 0, loy = 0, hiy = 0, lox = 0, hix = 0, loI = 0, hiI = 0;
    const flush = () => {
      if (n === 0) return;
      if (pen) ctx.lineTo(fx, fy); else ctx.moveTo(fx, fy);
      pen = true;
      if (n > 2) {
        if (loI <= hiI) { ctx.lineTo(lox, loy); ctx.lineTo(hix, hiy); }
        else { ctx.lineTo(hix, hiy); ctx.lineTo(lox, loy); }
      }
      if (n > 1) ctx.lineTo(lx, ly);
      n = 0;
    };
    ctx.beginPath();
    for (let i = 0; i < d.y.length; i++) {
      const xv = d.x[i], yv = d.y[i] * d.k;
      if (d.seg && i > 0 && d.seg[i] !== d.seg[i - 1]) { flush(); pen = false; col = NaN; }
      if (!isFinite(xv) || !isFinite(yv)) { flush(); pen = false; col = NaN; continue; }
      const px = X(xv), py = Y(yv), c = Math.round(px);
      if (c !== col) { flush(); col = c; fx = lx = lox = hix = px; fy = ly = loy = hiy = py; loI = hiI = i; n = 1; continue; }
      n += 1; lx = px; ly = py;
      if (py < loy) { loy = py; lox = px; loI = i; }
      if (py > hiy) { hiy = py; hix = px; hiI = i; }
    }
    flush();
    ctx.stroke();
  }

  // Sizes the canvas's backing store to its displayed size (read once per resize, not per
  // redraw: reading layout sizes in a redraw would force a layout).
  function sizeCanvas(g) {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(g.canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(g.canvas.clientHeight * dpr));
    if (g.canvas.width !== w || g.canvas.height !== h) { g.canvas.width = w; g.canvas.height = h; }
  }

  function drawCurves(g, drawn, xa, ya) {
    const cv = g.canvas, ctx = g.ctx, w = cv.width, h = cv.height;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.clearRect(0, 0, w, h);
    const X = (v) => (v - xa.lo) / (xa.hi - xa.lo) * w;
    const Y = (v) => h - (v - ya.lo) / (ya.hi - ya.lo) * h;
    const names = [];
    const unit = w / (W - ML - MR);  // canvas pixels per SVG unit: line widths match the axes'
    ctx.lineJoin = "round";
    ctx.globalAlpha = 0.5;
    ctx.lineWidth = 1.4 * unit;
    ctx.setLineDash([5 * unit, 3 * unit]);
    for (const d of drawn) if (d.db) { ctx.strokeStyle = d.color; strokeCurve(ctx, d.db, X, Y); names.push("base:" + d.i); }
    ctx.globalAlpha = 1;
    ctx.setLineDash([]);
    ctx.lineWidth = 1.6 * unit;
    for (const d of drawn) { ctx.strokeStyle = d.color; strokeCurve(ctx, d.dc, X, Y); names.push("cur:" + d.i); }
    cv.dataset.curves = names.join(" ");
  }

  function allZero(d) {
    for (let i = 0; i < d.y.length; i++) if (d.y[i] !== 0 && !isNaN(d.y[i])) return false;
    return true;
  }

  // -- one plot ---------------------------------------------------------------------------
  // Each plot is an SVG (axes, labels, event marks, impact point: rewritten only when they
  // change) with a canvas over its plot area for the curves: thousands of points per redraw
  // cost the browser no DOM, style or layout work on a canvas.

  function setHTML(el, html) {
    if (el.__html !== html) { el.innerHTML = html; el.__html = html; }
  }

  function drawPlot(spec) {
    const fig = $("fig-" + spec.id);
    const g = fig.__g;
    const cur = S.current;
    const base = S.overlay && S.baseline ? S.baseline : null;
    const drawn = [];
    const keys = [];
    spec.series.forEach((s, i) => {
      const dc = seriesData(cur, spec, s);
      if (!dc) return;
      const db = base ? seriesData(base, spec, s) : null;
      const color = COLORS[i % COLORS.length];
      if (!spec.xy && allZero(dc) && (!db || allZero(db))) {
        keys.push('<span class="key zero" title="identically zero: not drawn">' + esc(s.label) + " \u2261 0</span>");
        return;
      }
      drawn.push({ s: s, i: i, color: color, dc: dc, db: db });
      keys.push('<span class="key"><i style="border-color:' + color + '"></i>' + esc(s.label) + "</span>");
    });
    const all = [];
    for (const d of drawn) { all.push(d.dc); if (d.db) all.push(d.db); }
    const [xlo0, xhi0, ylo0, yhi0] = extent(all);
    let xa = axisRange(spec.xy ? Math.min(0, xlo0) : 0, xhi0, 6);
    // A floor (session.PLOTS): a tension is never negative, and its numerical noise of a
    // tenth of a unit below zero must not start the axis a whole step down.
    let ylo = spec.id === "traj" ? 0 : spec.floor !== undefined ? spec.floor : ylo0, yhi = yhi0;
    if (spec.id === "track") {  // a map: north (downrange) up from 0, east (crossrange) right,
      // centred on 0 and at least +-5 % of the downrange span wide
      const r = Math.max(0.05 * (yhi0 - Math.min(0, ylo0)), Math.abs(xlo0), Math.abs(xhi0));
      xa = axisRange(-r, r, 6);
      ylo = Math.min(0, ylo0);
    }
    const ya = axisRange(ylo, yhi, 5);
    const pw = W - ML - MR, ph = H - MT - MB;
    const sx = (v) => ML + (v - xa.lo) / (xa.hi - xa.lo) * pw;
    const sy = (v) => MT + ph - (v - ya.lo) / (ya.hi - ya.lo) * ph;
    const ax = [];
    for (const v of xa.ticks) {
      const X = sx(v).toFixed(1);
      ax.push('<line class="grid" x1="' + X + '" x2="' + X + '" y1="' + MT + '" y2="' + (MT + ph) + '"/>');
      ax.push('<text x="' + X + '" y="' + (MT + ph + 14) + '" text-anchor="middle">' + fmt(v, xa.digits) + "</text>");
    }
    for (const v of ya.ticks) {
      const Y = sy(v).toFixed(1);
      ax.push('<line class="grid" x1="' + ML + '" x2="' + (ML + pw) + '" y1="' + Y + '" y2="' + Y + '"/>');
      ax.push('<text x="' + (ML - 4) + '" y="' + (sy(v) + 4).toFixed(1) + '" text-anchor="end">' + fmt(v, ya.digits) + "</text>");
    }
    ax.push('<rect class="axis" x="' + ML + '" y="' + MT + '" width="' + pw + '" height="' + ph + '"/>');
    ax.push('<text x="' + (ML + pw / 2) + '" y="' + (H - 4) + '" text-anchor="middle">' + esc(spec.xlabel) + "</text>");
    ax.push('<text transform="translate(12,' + (MT + ph / 2) + ') rotate(-90)" text-anchor="middle">' + esc(spec.ylabel) + "</text>");
    setHTML(g.axes, ax.join(""));
    const ev = [];
    if (!spec.xy) {  // event times, labels staggered so that they do not overlap
      let lastX = -1e9, row = 0;
      for (const e of cur.events) {
        if (e.kind === "release" || e.kind === "impact") continue;
        const X = sx(e.t_s);
        if (X < ML || X > ML + pw) continue;
        row = X - lastX < 70 ? row + 1 : 0;
        lastX = X;
        ev.push('<line class="ev" x1="' + X.toFixed(1) + '" x2="' + X.toFixed(1) + '" y1="' + MT + '" y2="' + (MT + ph) + '"><title>' + esc(e.name + " (" + e.kind + ") at " + show(S.display.time, e.t_s) + " " + S.display.time.unit) + "</title></line>");
        ev.push('<text class="evl" x="' + (X + 3).toFixed(1) + '" y="' + (MT + 10 + 11 * (row % 3)) + '">' + esc(e.name) + "</text>");
      }
    }
    setHTML(g.events, ev.join(""));
    drawCurves(g, drawn, xa, ya);
    let note = "", marks = "";
    if (spec.xy) {
      const n = cur.t.length;
      const yc = cur.ch[spec.series[0].ch], xc = cur.ch[spec.x];
      if (n > 0 && cur.ok) {
        marks = '<circle cx="' + sx(xc[n - 1]).toFixed(1) + '" cy="' + sy(yc[n - 1]).toFixed(1) + '" r="3.5" fill="#000"><title>impact</title></circle>';
      }
      const exag = (ph / (ya.hi - ya.lo)) / (pw / (xa.hi - xa.lo));
      note = '<span class="note">vertical scale \u00d7' + fmt(exag, exag < 10 ? 1 : 0) + " of horizontal</span>";
    }
    setHTML(g.marks, marks);
    if (base) keys.push('<span class="note">dashed: baseline</span>');
    const cap = '<span class="title">' + esc(spec.title) + "</span>" + keys.join("") + note;
    setHTML(g.caption, cap);
    g.scale = { sx: sx, xa: xa, ya: ya, pw: pw, drawn: drawn };
  }

  // Hover readout on the time plots: values of every curve at the pointer's time.
  function onHover(spec, evt) {
    const fig = $("fig-" + spec.id);
    const g = fig.__g, sc = g.scale;
    if (!sc || spec.xy || !S.current) return;
    const r = g.svg.getBoundingClientRect();
    const px = (evt.clientX - r.left) * (W / r.width);
    const tv = sc.xa.lo + (px - ML) / sc.pw * (sc.xa.hi - sc.xa.lo);
    const t = S.current.t;
    if (px < ML || px > ML + sc.pw || t.length === 0) { g.hair.setAttribute("visibility", "hidden"); return; }
    let lo = 0, hi = t.length - 1;
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (t[mid] < tv) lo = mid; else hi = mid; }
    const i = Math.abs(t[hi] - tv) < Math.abs(t[lo] - tv) ? hi : lo;
    g.hair.setAttribute("x1", sc.sx(t[i]).toFixed(1));
    g.hair.setAttribute("x2", sc.sx(t[i]).toFixed(1));
    g.hair.setAttribute("visibility", "visible");
    const T = S.display.time;
    const parts = ["t = " + fmt(t[i], T.decimals) + " " + T.unit];
    for (const d of sc.drawn) parts.push(d.s.label + " " + show(d.s, d.dc.y[i]) + " " + d.s.unit);
    g.readout.textContent = parts.join(", ");
  }

  // -- summary, events, status --------------------------------------------------------------
  function summaryTable() {
    const cur = S.current.summary, base = S.overlay && S.baseline ? S.baseline.summary : null;
    let h = "<tr><th>quantity</th><th>value</th><th></th>" + (base ? "<th>baseline</th><th>\u0394</th>" : "") + "</tr>";
    for (const k of S.config.summary_rows) {
      if (!(k in cur)) continue;
      const d = outD(k);
      h += '<tr><td title="' + esc(k) + '">' + esc(d.label) + "</td><td>" + show(d, cur[k]) + '</td><td class="unit">' + esc(d.unit) + "</td>";
      if (base) {
        const [cls, text] = showDelta(d, cur[k], base[k]);
        h += "<td>" + show(d, base[k]) + '</td><td class="' + cls + '">' + text + "</td>";
      }
      h += "</tr>";
    }
    setHTML($("summary"), h);
    const w = S.current.summary.warnings || [];
    setHTML($("warnings"), w.length
      ? w.map((x) => '<div class="warn">warning: ' + esc(x) + "</div>").join("")
      : '<div class="none">no warnings</div>');
    const stages = cur.stages || [];
    const bstages = base ? base.stages || [] : [];
    let st = "<tr><th>quantity</th>";
    for (const s of stages) st += "<th>" + esc(s.name) + "</th>" + (base ? "<th>\u0394</th>" : "");
    st += "<th></th></tr>";
    for (const f of Object.keys(S.config.stage_units)) {
      const d = outD(f);
      st += '<tr><td title="' + esc(f) + '">' + esc(d.label) + "</td>";
      stages.forEach((s, j) => {
        st += "<td>" + show(d, s[f]) + "</td>";
        if (base) {
          const b = bstages[j] && bstages[j].name === s.name ? bstages[j][f] : null;
          const [cls, text] = showDelta(d, s[f], b);
          st += '<td class="' + cls + '">' + text + "</td>";
        }
      });
      st += '<td class="unit">' + esc(d.unit) + "</td></tr>";
    }
    setHTML($("stages"), st);
    const T = S.display.time;
    let ev = "<tr><th>event</th><th>kind</th><th>" + esc(T.column_label) + "</th></tr>";
    for (const e of S.current.events) ev += "<tr><td>" + esc(e.name) + "</td><td>" + esc(e.kind) + "</td><td>" + show(T, e.t_s) + "</td></tr>";
    setHTML($("events"), ev);
  }

  function statusLine() {
    const c = S.current;
    const st = $("status");
    st.textContent = "status: " + c.status + (c.message ? " \u2013 " + c.message : "") + " (" + c.model + ")";
    st.className = "status" + (c.ok ? "" : " bad");
    const s = c.summary;
    const part = (k, words) => { const d = outD(k); return words + show(d, s[k]) + " " + d.unit; };
    $("impact").textContent = c.ok
      ? "impact: " + part("impact_downrange_m", "downrange ") + ", " + part("impact_crossrange_m", "crossrange ") +
        ", " + part("impact_time_s", "at ") + ", " + part("impact_speed_mps", "")
      : "no impact";
  }

  function redraw() {
    for (const spec of PLOTS) drawPlot(spec);
    summaryTable();
    statusLine();
    $("plots").classList.remove("stale");
  }

  // -- errors -----------------------------------------------------------------------------
  function clearError() {
    S.lastError = null;
    $("error").hidden = true;
    for (const el of document.querySelectorAll(".ctl.invalid")) el.classList.remove("invalid");
  }

  function showError(err) {
    S.lastError = err;
    S.errors += 1;
    const box = $("error");
    box.innerHTML = "<b>" + esc(err.type) + "</b>" +
      (err.field ? ' in <span class="field">' + esc(err.field) + "</span>" : "") +
      ": " + esc(err.message) + "<br><small>The plots show the last flight that could be flown.</small>";
    box.hidden = false;
    for (const el of document.querySelectorAll(".ctl.invalid")) el.classList.remove("invalid");
    if (err.field) {
      const top = err.field.split(".")[0];
      for (const el of document.querySelectorAll(".ctl")) {
        const p = el.dataset.path;
        if (p === err.field || (!S.params.some((q) => q.path === err.field) && p.split(".")[0] === top)) {
          el.classList.add("invalid");
        }
      }
    }
    $("plots").classList.add("stale");
  }

  // -- flying -----------------------------------------------------------------------------
  // Resolves after the next frame has been rendered: requestAnimationFrame runs just before
  // style, layout and paint; a message posted from it is handled after them.
  function frame() {
    return new Promise((resolve) => requestAnimationFrame(() => {
      const ch = new MessageChannel();
      ch.port1.onmessage = () => resolve();
      ch.port2.postMessage(null);
    }));
  }

  function sameJob(job, values, model) {
    if (!job || job.model !== model) return false;
    const a = Object.keys(job.values), b = Object.keys(values);
    return a.length === b.length && a.every((k) => job.values[k] === values[k]);
  }

  // A slider's release usually repeats the values its last drag step already sent: then the
  // request under way (or waiting) is the one whose redraw the release waits for.
  function requestFly(t0) {
    const values = Object.assign({}, S.values);
    const last = S.pending || (S.inflight ? S.current_job : null);
    if (last && sameJob(last, values, S.model)) {
      if (t0 !== null && last.t0 === null) last.t0 = t0;
      return;
    }
    S.pending = { values: values, model: S.model, t0: t0 };
    if (!S.inflight) pump();
  }

  // One request at a time; the newest waiting values go next (older ones are dropped).
  async function pump() {
    const job = S.pending;
    S.pending = null;
    S.inflight = true;
    S.current_job = job;
    const tSent = performance.now();
    let flight = null, tFetched = tSent, tDrawn = tSent;
    try {
      const resp = await fetch("/api/fly", {
        method: "POST",
        headers: { "Content-Type": "application/json" },
        body: JSON.stringify({ values: job.values, model: job.model }),
      });
      const data = await resp.json();
      tFetched = performance.now();
      if (data.error) showError(data.error);
      else {
        flight = data.flight;
        S.current = decode(flight);
        clearError();
        redraw();
        S.flights += 1;
      }
      tDrawn = performance.now();
    } catch (e) {
      showError({ type: "ConnectionError", message: "the explorer server did not answer (" + e + ")" });
    } finally {
      S.inflight = false;
      if (S.pending) pump();
    }
    if (job.t0 === null) return;
    await frame();  // a hidden page renders no frames: nothing waits on this but the record
    const tEnd = performance.now();
    const ms = tEnd - job.t0;
    const tm = flight ? flight.timing : null;
    S.latencies.push({ ms: ms, cached: flight ? flight.cached : null, error: !flight,
                       fetch_ms: tFetched - tSent, draw_ms: tDrawn - tFetched,
                       frame_ms: tEnd - tDrawn, queued_ms: Math.max(0, tSent - job.t0),
                       simulate_ms: tm ? tm.simulate_ms : null,
                       server_ms: tm ? tm.scenario_ms + tm.simulate_ms + tm.encode_ms : null });
    if (S.latencies.length > 1000) S.latencies.shift();
    $("latency").textContent = "redrawn " + ms.toFixed(0) + " ms after the change" +
      (tm ? " (flight " + tm.simulate_ms.toFixed(1) + " ms)" : "");
  }

  // -- controls ---------------------------------------------------------------------------
  function buildControls() {
    const form = $("params");
    S.params.forEach((p, i) => {
      const div = document.createElement("div");
      div.className = "ctl";
      div.dataset.path = p.path;
      div.innerHTML =
        '<label for="num-' + i + '" title="' + esc(p.path) + '">' + esc(p.label) +
        ' <span class="unit">[' + esc(p.unit) + "]</span></label>" +
        '<div class="row"><input type="range" id="rng-' + i + '" min="' + p.min + '" max="' + p.max +
        '" step="' + p.step + '" value="' + p.value + '" aria-label="' + esc(p.label) + '">' +
        '<input type="text" inputmode="decimal" id="num-' + i + '" value="' + p.value + '"></div>' +
        '<div class="base">' + esc(p.path) + " = " + p.value + "</div>";
      form.appendChild(div);
      const rng = div.querySelector("input[type=range]"), num = div.querySelector("input[type=text]");
      const set = (text) => {
        if (Number(text) === p.value && String(text).trim() !== "") delete S.values[p.path];
        else S.values[p.path] = String(text);
        div.classList.toggle("changed", p.path in S.values);
      };
      rng.addEventListener("input", () => { num.value = rng.value; set(rng.value); requestFly(null); });
      rng.addEventListener("change", () => { num.value = rng.value; set(rng.value); requestFly(performance.now()); });
      num.addEventListener("change", () => {
        set(num.value);
        const v = Number(num.value);
        if (num.value.trim() !== "" && isFinite(v)) rng.value = v;
        requestFly(performance.now());
      });
      num.addEventListener("keydown", (e) => { if (e.key === "Enter") { e.preventDefault(); num.blur(); num.focus(); } });
    });
  }

  function setControls(values) {
    S.params.forEach((p, i) => {
      const v = p.path in values ? values[p.path] : String(p.value);
      $("rng-" + i).value = v;
      $("num-" + i).value = v;
      $("rng-" + i).parentNode.parentNode.classList.toggle("changed", p.path in values);
    });
  }

  function buildPlots() {
    const sec = $("plots");
    const pct = (v, of) => (100 * v / of).toFixed(4) + "%";
    for (const spec of PLOTS) {
      const fig = document.createElement("figure");
      fig.id = "fig-" + spec.id;
      fig.innerHTML = '<figcaption><span class="cap"></span><span class="readout"></span></figcaption>' +
        '<div class="plotbox"><svg class="plot" viewBox="0 0 ' + W + " " + H + '" xmlns="http://www.w3.org/2000/svg">' +
        '<g class="axes"></g><g class="events"></g><g class="marks"></g>' +
        '<line class="hair" x1="0" x2="0" y1="' + MT + '" y2="' + (H - MB) + '" visibility="hidden"/></svg>' +
        '<canvas class="curves" id="' + spec.id + '-canvas" style="left:' + pct(ML, W) + ";top:" + pct(MT, H) +
        ";width:" + pct(W - ML - MR, W) + ";height:" + pct(H - MT - MB, H) + '"></canvas></div>';
      sec.appendChild(fig);
      const svg = fig.querySelector("svg");
      const canvas = fig.querySelector("canvas");
      fig.__g = {
        svg: svg, axes: svg.querySelector(".axes"), events: svg.querySelector(".events"),
        marks: svg.querySelector(".marks"), hair: svg.querySelector(".hair"),
        canvas: canvas, ctx: canvas.getContext("2d"),
        caption: fig.querySelector(".cap"), readout: fig.querySelector(".readout"), scale: null,
      };
      fig.querySelector(".readout").id = spec.id + "-readout";
      const box = fig.querySelector(".plotbox");
      box.addEventListener("mousemove", (e) => onHover(spec, e));
      box.addEventListener("mouseleave", () => fig.__g.hair.setAttribute("visibility", "hidden"));
      new ResizeObserver(() => {
        sizeCanvas(fig.__g);
        const sc = fig.__g.scale;
        if (sc) drawCurves(fig.__g, sc.drawn, sc.xa, sc.ya);
      }).observe(canvas);
      sizeCanvas(fig.__g);
    }
  }

  async function init() {
    const [cfg, display] = await Promise.all(
      ["/api/config", "/api/display"].map((u) => fetch(u).then((r) => r.json())));
    S.config = cfg;
    S.display = display;
    PLOTS = cfg.plots.map(plotSpec);
    S.params = cfg.parameters;
    S.model = cfg.model;
    $("scenario-name").textContent = cfg.scenario;
    document.title = "chutesim explore: " + cfg.scenario;
    const sel = $("model");
    for (const m of cfg.models) {
      const o = document.createElement("option");
      o.value = m; o.textContent = m; o.selected = m === cfg.model;
      sel.appendChild(o);
    }
    sel.addEventListener("change", () => { S.model = sel.value; requestFly(performance.now()); });
    $("overlay").addEventListener("change", (e) => { S.overlay = e.target.checked; if (S.current) redraw(); });
    $("set-baseline").addEventListener("click", () => {
      if (!S.current || S.lastError) return;
      S.baseline = S.current;
      S.baselineValues = Object.assign({}, S.values);
      redraw();
    });
    $("reset").addEventListener("click", () => {
      S.values = {};
      setControls({});
      requestFly(performance.now());
    });
    S._redraw = redraw;  // for benches
    S._decode = decode;
    buildControls();
    buildPlots();
    S.baseline = decode(cfg.baseline);
    S.current = S.baseline;
    redraw();
    S.ready = true;
  }

  init().catch((e) => showError({ type: "ConnectionError", message: "could not load the explorer (" + e + ")" }));
})();

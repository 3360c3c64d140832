/* Zoomable time-series panels of a udrobot-bench report (bench/report/interactive.py embeds this file
   after the JSON document #tsplot-data). No library, no network: a canvas per panel, another on top of
   it for the cursor and the selection. Drag to zoom the time axis of every panel, double-click to
   reset, hover for the values of the nearest embedded sample. Times in s, values in their column's unit. */
(function () {
  "use strict";
  var data = JSON.parse(document.getElementById("tsplot-data").textContent);
  var root = document.getElementById("tsplot");
  var H = 196, PAD = {l: 62, r: 14, t: 26, b: 36};
  var t = data.t.map(function (x) { return x * data.time_quantum_s; });
  if (t.length === 0) { return; }
  var full = [t[0], t[t.length - 1] > t[0] ? t[t.length - 1] : t[0] + 1], view = full.slice();
  var drag = null, cursor = null;
  var panels = data.panels.map(makePanel);

  function makePanel(spec, index) {
    var box = document.createElement("div"), base = document.createElement("canvas");
    var over = document.createElement("canvas"), read = document.createElement("div");
    box.className = "tsp"; read.className = "tsp-read"; over.className = "tsp-over";
    box.appendChild(base); box.appendChild(over); box.appendChild(read); root.appendChild(box);
    var series = spec.series.map(function (s) {
      return {spec: s, v: s.v.map(function (x) { return x === null ? NaN : x * s.quantum; }),
              digits: Math.max(0, Math.round(-Math.log10(s.quantum)))};
    });
    var p = {spec: spec, series: series, base: base, over: over, read: read, box: box, first: index === 0};
    over.addEventListener("mousedown", function (e) { drag = {x0: px(p, e), x1: px(p, e)}; e.preventDefault(); });
    over.addEventListener("mousemove", function (e) {
      cursor = toTime(p, px(p, e));
      if (drag) { drag.x1 = px(p, e); drag.panel = p; }
      overlays();
    });
    over.addEventListener("mouseleave", function () { cursor = null; overlays(); });
    over.addEventListener("dblclick", function () { view = full.slice(); drawAll(); });
    return p;
  }

  window.addEventListener("mouseup", function () {
    if (!drag) { return; }
    var p = drag.panel, a = drag.x0, b = drag.x1;
    drag = null;
    if (p && Math.abs(b - a) > 4) {
      var t0 = Math.max(full[0], toTime(p, Math.min(a, b))), t1 = Math.min(full[1], toTime(p, Math.max(a, b)));
      if (t1 - t0 > 2 * data.time_quantum_s) { view = [t0, t1]; }
    }
    drawAll();
  });
  window.addEventListener("resize", drawAll);

  function px(p, e) { return e.clientX - p.over.getBoundingClientRect().left; }
  function plotWidth(p) { return p.box.clientWidth - PAD.l - PAD.r; }
  function toX(p, time) { return PAD.l + (time - view[0]) / (view[1] - view[0]) * plotWidth(p); }
  function toTime(p, x) { return view[0] + (x - PAD.l) / plotWidth(p) * (view[1] - view[0]); }
  function lowerBound(time) {            // first index with t[i] >= time
    var lo = 0, hi = t.length;
    while (lo < hi) { var mid = (lo + hi) >> 1; if (t[mid] < time) { lo = mid + 1; } else { hi = mid; } }
    return lo;
  }
  function nearest(time) {
    var i = Math.min(lowerBound(time), t.length - 1);
    return i > 0 && time - t[i - 1] < t[i] - time ? i - 1 : i;
  }
  function niceStep(span, count) {
    var raw = span / count, mag = Math.pow(10, Math.floor(Math.log10(raw))), r = raw / mag;
    return (r < 1.5 ? 1 : r < 3.5 ? 2 : r < 7.5 ? 5 : 10) * mag;
  }
  function ticks(lo, hi, count) {
    var step = niceStep(hi - lo, count), out = [];
    for (var v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) {
      out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
    }
    return {values: out, digits: Math.max(0, -Math.floor(Math.log10(step)))};
  }
  function setup(canvas, w) {
    var ratio = window.devicePixelRatio || 1;
    canvas.width = Math.round(w * ratio); canvas.height = Math.round(H * ratio);
    canvas.style.width = w + "px"; canvas.style.height = H + "px";
    var ctx = canvas.getContext("2d");
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    return ctx;
  }
  function hatchPattern(ctx, colour) {
    var c = document.createElement("canvas"); c.width = c.height = 8;
    var g = c.getContext("2d"); g.strokeStyle = colour; g.globalAlpha = 0.5; g.lineWidth = 1;
    g.beginPath(); g.moveTo(0, 8); g.lineTo(8, 0); g.stroke();
    return ctx.createPattern(c, "repeat");
  }
  function valueRange(p, i0, i1) {     // the values in view, the panel's "include" values, at least min_span wide
    var lo = Infinity, hi = -Infinity;
    p.series.forEach(function (s) {
      for (var i = i0; i <= i1; i++) { var v = s.v[i]; if (v < lo) { lo = v; } if (v > hi) { hi = v; } }
    });
    (p.spec.include || []).forEach(function (v) { lo = Math.min(lo, v); hi = Math.max(hi, v); });
    if (!isFinite(lo)) { lo = -1; hi = 1; }
    var grow = Math.max(0, (p.spec.min_span || 1e-3) - (hi - lo)) / 2;
    lo -= grow; hi += grow;
    var span = hi - lo;
    return [lo - 0.08 * span, hi + 0.08 * span];
  }

  function draw(p) {
    var w = p.box.clientWidth, ctx = setup(p.base, w), bottom = H - PAD.b, pw = plotWidth(p);
    setup(p.over, w);
    var i0 = Math.max(0, lowerBound(view[0]) - 1), i1 = Math.min(t.length - 1, lowerBound(view[1]));
    var yr = valueRange(p, i0, i1);
    p.y = function (v) {
      var f = (v - yr[0]) / (yr[1] - yr[0]);
      return p.spec.invert ? PAD.t + f * (bottom - PAD.t) : bottom - f * (bottom - PAD.t);
    };
    ctx.font = "11px sans-serif";
    ctx.save(); ctx.beginPath(); ctx.rect(PAD.l, PAD.t, pw, bottom - PAD.t); ctx.clip();
    data.stages.forEach(function (s) {
      ctx.globalAlpha = 0.10; ctx.fillStyle = s.colour;
      ctx.fillRect(toX(p, s.start_s), PAD.t, toX(p, s.end_s) - toX(p, s.start_s), bottom - PAD.t);
    });
    ctx.globalAlpha = 1;
    data.faults.forEach(function (f) {
      ctx.fillStyle = hatchPattern(ctx, f.colour);
      ctx.fillRect(toX(p, f.start_s), PAD.t, toX(p, f.end_s) - toX(p, f.start_s), bottom - PAD.t);
    });
    data.events.forEach(function (e) {
      ctx.strokeStyle = e.colour; ctx.lineWidth = e.kind === "try" ? 0.8 : 1.2;
      ctx.setLineDash(e.kind === "try" ? [2, 3] : [6, 4]);
      ctx.beginPath(); ctx.moveTo(toX(p, e.time_s), PAD.t); ctx.lineTo(toX(p, e.time_s), bottom); ctx.stroke();
    });
    var yt = ticks(Math.min(yr[0], yr[1]), Math.max(yr[0], yr[1]), 5), xt = ticks(view[0], view[1], 8);
    ctx.setLineDash([]); ctx.strokeStyle = "#e3e3e3"; ctx.lineWidth = 1;
    yt.values.forEach(function (v) {
      ctx.beginPath(); ctx.moveTo(PAD.l, p.y(v)); ctx.lineTo(PAD.l + pw, p.y(v)); ctx.stroke();
    });
    p.series.forEach(function (s) { line(ctx, p, s, i0, i1); });
    ctx.restore();
    ctx.fillStyle = "#333"; ctx.strokeStyle = "#999"; ctx.setLineDash([]);
    ctx.strokeRect(PAD.l, PAD.t, pw, bottom - PAD.t);
    ctx.textAlign = "right"; ctx.textBaseline = "middle";
    yt.values.forEach(function (v) { ctx.fillText(v.toFixed(yt.digits), PAD.l - 5, p.y(v)); });
    ctx.textAlign = "center"; ctx.textBaseline = "top";
    xt.values.forEach(function (v) { ctx.fillText(v.toFixed(xt.digits), toX(p, v), bottom + 4); });
    ctx.fillStyle = "#555"; ctx.fillText("time (s)", PAD.l + pw / 2, bottom + 19);
    ctx.fillStyle = "#222"; ctx.textAlign = "left"; ctx.textBaseline = "alphabetic"; ctx.font = "bold 13px sans-serif";
    ctx.fillText(p.spec.title, PAD.l, 16);
    var x = PAD.l + ctx.measureText(p.spec.title).width + 18;
    ctx.font = "12px sans-serif";
    p.series.forEach(function (s) {             // the legend: a swatch of the line, its label in dark text
      ctx.strokeStyle = s.spec.colour; ctx.lineWidth = 2.5; ctx.setLineDash(s.spec.dash ? [5, 3] : []);
      ctx.beginPath(); ctx.moveTo(x, 12); ctx.lineTo(x + 18, 12); ctx.stroke(); ctx.setLineDash([]);
      ctx.fillStyle = "#333"; ctx.fillText(s.spec.label, x + 23, 16);
      x += 23 + ctx.measureText(s.spec.label).width + 16;
    });
    if (p.first) { labels(ctx, p); }
  }

  function line(ctx, p, s, i0, i1) {
    ctx.strokeStyle = s.spec.colour; ctx.lineWidth = s.spec.dash ? 1.1 : 1.3;
    ctx.setLineDash(s.spec.dash ? [6, 4] : []);
    ctx.beginPath();
    var open = false, prev = NaN;
    for (var i = i0; i <= i1; i++) {
      var v = s.v[i], x = toX(p, t[i]);
      if (isNaN(v) || (s.spec.wrap && Math.abs(v - prev) > Math.PI)) { open = false; }
      if (!isNaN(v)) {
        if (!open) { ctx.moveTo(x, p.y(v)); open = true; } else {
          if (s.spec.step) { ctx.lineTo(x, p.y(prev)); }
          ctx.lineTo(x, p.y(v));
        }
      }
      prev = v;
    }
    ctx.stroke();
  }

  function labels(ctx, p) {           // stage numbers, fault names, grasp / release / try labels (first panel)
    ctx.font = "bold 10px sans-serif"; ctx.textAlign = "center"; ctx.textBaseline = "middle";
    data.stages.forEach(function (s) {
      var a = Math.max(toX(p, s.start_s), PAD.l), b = Math.min(toX(p, s.end_s), PAD.l + plotWidth(p));
      if (b - a < 18) { return; }
      ctx.fillStyle = s.colour; ctx.beginPath(); ctx.arc((a + b) / 2, PAD.t + 9, 7, 0, 2 * Math.PI); ctx.fill();
      ctx.fillStyle = "#fff"; ctx.fillText(String(s.stage), (a + b) / 2, PAD.t + 9);
    });
    ctx.font = "10px sans-serif"; ctx.textAlign = "left";
    data.faults.concat(data.events).forEach(function (m) {
      var x = toX(p, m.time_s === undefined ? m.start_s : m.time_s);
      if (x < PAD.l || x > PAD.l + plotWidth(p)) { return; }
      ctx.fillStyle = m.colour; ctx.fillText(m.label, x + 3, PAD.t + 26);
    });
  }

  function overlays() {
    panels.forEach(function (p) {
      var ctx = p.over.getContext("2d"), ratio = window.devicePixelRatio || 1;
      ctx.setTransform(1, 0, 0, 1, 0, 0); ctx.clearRect(0, 0, p.over.width, p.over.height);
      ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
      if (drag && drag.panel) {
        ctx.fillStyle = "rgba(76, 114, 176, 0.18)";
        ctx.fillRect(Math.min(drag.x0, drag.x1), PAD.t, Math.abs(drag.x1 - drag.x0), H - PAD.b - PAD.t);
      }
      if (cursor === null || cursor < view[0] || cursor > view[1]) { p.read.textContent = ""; return; }
      var i = nearest(cursor), x = toX(p, t[i]);
      ctx.strokeStyle = "#555"; ctx.lineWidth = 0.8;
      ctx.beginPath(); ctx.moveTo(x, PAD.t); ctx.lineTo(x, H - PAD.b); ctx.stroke();
      p.read.textContent = "t = " + t[i].toFixed(3) + " s   " + p.series.map(function (s) {
        var v = s.v[i];
        var unit = s.spec.unit && s.spec.unit !== "1" ? " " + s.spec.unit : "";
        return s.spec.label + " " + (isNaN(v) ? "n/a" : v.toFixed(s.digits)) + unit;
      }).join("   ");
    });
  }

  function drawAll() {                 // data-view: the time axis shown (s), for a reader of the page's DOM
    panels.forEach(draw); overlays();
    root.setAttribute("data-view", view[0].toFixed(3) + " " + view[1].toFixed(3));
  }
  drawAll();
})();

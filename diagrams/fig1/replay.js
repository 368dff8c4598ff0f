/* smcosim's browser replay (diagrams/fig1/replay.py): the robot in 3-D on a timeline, the
   main signals on the same time axis, any logged signal one pick away. The data is the JSON
   of diagrams.fig1.replay_data, embedded in the page; plotly.js is embedded beside it. */
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("replay-data").textContent);
  const F = D.frames, S = D.scene, P = D.panels;
  const nF = F.t.length, tEnd = F.t[nF - 1];

  function f4(o) {  // {"f4": base64 little-endian float32, "shape": [...]}
    const bin = atob(o.f4), bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    return new Float32Array(bytes.buffer);
  }
  function column(flat, ncols, j) {
    const out = new Array(flat.length / ncols);
    for (let i = 0; i < out.length; i++) out[i] = flat[i * ncols + j];
    return out;
  }
  function series(s) {  // {"t", "y"} -> {t: Array, cols: [Array, ...]}
    const t = Array.from(f4(s.t)), y = f4(s.y), n = s.y.shape[1];
    const cols = [];
    for (let j = 0; j < n; j++) cols.push(column(y, n, j));
    return {t: t, cols: cols};
  }

  // ---------------------------------------------------------------- the robot in 3-D
  const robot = document.getElementById("robot");
  const line3 = (name, color, width, dash) => ({type: "scatter3d", mode: "lines", name: name,
    x: [], y: [], z: [], line: {color: color, width: width, dash: dash || "solid"}});
  const dots3 = (name, color, size, symbol) => ({type: "scatter3d", mode: "markers",
    name: name, x: [], y: [], z: [], marker: {color: color, size: size, symbol: symbol}});
  const links = line3("links", "black", 6);
  links.mode = "lines+markers";
  links.marker = {color: "black", size: 3};
  const moving = [links, line3("nozzle to p", "black", 3, "dash"),
    dots3("tool point p", "#d62728", 5, "circle"), line3("trace (spraying)", "#d62728", 3),
    dots3("points (RRS inactive)", "#2ca02c", 4, "square"),
    dots3("points (RRS active)", "red", 6, "square")];
  const fixed = [
    Object.assign(line3("desired path p_ref", "#1f77b4", 2, "dot"),
                  {x: S.p_ref[0], y: S.p_ref[1], z: S.p_ref[2]}),
    Object.assign(line3("canvas planes a, b, c, d", "grey", 2, "dash"),
                  {x: S.canvas[0], y: S.canvas[1], z: S.canvas[2]})];
  // fixed axes: every frame's robot and the path fit
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  const grow = (x, i) => { lo[i] = Math.min(lo[i], x); hi[i] = Math.max(hi[i], x); };
  F.links.forEach(L => L.forEach((row, i) => row.forEach(x => grow(x, i))));
  S.p_ref.forEach((row, i) => row.forEach(x => grow(x, i)));
  S.sides.forEach(y => fixed.push(Object.assign(line3("side plane", "#bbbbbb", 2),
    {x: [lo[0], hi[0]], y: [y, y], z: [lo[2], lo[2]], showlegend: false})));
  const span = lo.map((l, i) => Math.max(hi[i] - l, 0.05));
  const big = Math.max.apply(null, span);
  const axis = (i, name) => ({title: {text: name + " [m]"}, range: [lo[i], lo[i] + span[i]]});
  const el = 22 * Math.PI / 180, az = -125 * Math.PI / 180;
  const robotLayout = {
    margin: {l: 0, r: 0, t: 10, b: 0}, uirevision: "keep",
    legend: {x: 0, y: 1, font: {size: 10}, bgcolor: "rgba(255,255,255,0.6)"},
    scene: {xaxis: axis(0, "x"), yaxis: axis(1, "y"), zaxis: axis(2, "z"),
      aspectmode: "manual",
      aspectratio: {x: span[0] / big, y: span[1] / big, z: span[2] / big},
      camera: {eye: {x: 2 * Math.cos(el) * Math.cos(az), y: 2 * Math.cos(el) * Math.sin(az),
        z: 2 * Math.sin(el)}}},
  };

  // ------------------------------------------------------------ signals on one time axis
  const sig = document.getElementById("signals");
  const panels = [];  // {title, traces, log, range}
  const err = series(P.error_mm);
  panels.push({title: "tracking error ‖p*ref − p‖ [mm]", log: true, traces: [
    {name: "‖p*ref − p‖", x: err.t, y: err.cols[0], line: {color: "#1f77b4"}}]});
  const speeds = series(P.speed_ratio);
  panels.push({title: "joint speeds / their limits q̇ᵢ / q̇max,ᵢ (limits ±1)", traces:
    speeds.cols.map((c, j) => ({name: "q̇" + (j + 1) + " / " + P.qdot_max[j] + " rad/s",
      x: speeds.t, y: c})).concat([1, -1].map(v => ({name: "limit", x: [0, tEnd], y: [v, v],
      showlegend: v > 0, line: {color: "grey", dash: "dash"}})))});
  const act = P.activity, nAct = act.names.length, actT = Array.from(f4(act.t));
  const actZ = f4(act.z), nBins = actT.length, zRows = [];
  for (let i = 0; i < nAct; i++) zRows.push(Array.from(actZ.subarray(i * nBins, (i + 1) * nBins)));
  panels.push({title: "active constraints (φ ≥ 0, red)", heat: true, traces: [
    {type: "heatmap", name: "active", x: actT, y: act.names, z: zRows, zmin: 0, zmax: 1,
      showscale: false, colorscale: [[0, "#f2f2f2"], [1, "#d62728"]], xgap: 0, ygap: 1,
      hovertemplate: "%{y}: %{z}<br>t = %{x:.3f} s<extra></extra>"}]});
  P.gains.forEach(g => {
    panels.push({title: g.law + " switching gain and its bounds", traces: g.series.map((s, j) => {
      const v = series(s);
      return {name: g.names[j], x: v.t, y: v.cols[0], line: {dash: j ? "dot" : "solid"}};
    })});
  });
  panels.push({title: "signal:", chosen: true, traces: []});

  const sigLayout = {margin: {l: 60, r: 230, t: 10, b: 40}, showlegend: true,
    hovermode: "x", xaxis: {title: {text: "t [s]"}, range: [0, tEnd],
      anchor: "y" + panels.length}, annotations: []};
  const gap = 0.035, h = (1 - gap * (panels.length - 1)) / panels.length;
  const sigData = [];
  panels.forEach((pn, i) => {
    const ax = i ? "y" + (i + 1) : "y", top = 1 - i * (h + gap), bottom = top - h;
    const legend = i ? "legend" + (i + 1) : "legend";
    sigLayout[i ? "yaxis" + (i + 1) : "yaxis"] = {domain: [bottom, top], anchor: "x",
      type: pn.heat ? "category" : pn.log ? "log" : "linear", automargin: true,
      tickfont: {size: pn.heat ? 7 : 9}};
    sigLayout[legend] = {x: 1.01, xanchor: "left", y: top, yanchor: "top", font: {size: 9}};
    sigLayout.annotations.push({xref: "paper", yref: "paper", x: 0, y: top, xanchor: "left",
      yanchor: "bottom", showarrow: false, text: pn.title, font: {size: 11}});
    pn.axis = ax;
    pn.legend = legend;
    pn.traces.forEach(tr => sigData.push(Object.assign({type: "scatter", mode: "lines",
      line: {width: 1}}, tr, {xaxis: "x", yaxis: ax, legend: legend})));
  });
  const nFixedSig = sigData.length, chosen = panels[panels.length - 1];

  // ----------------------------------------------------------------- the timeline
  document.getElementById("title").textContent = D.title;
  const slider = document.getElementById("time"), clock = document.getElementById("clock");
  slider.max = String(nF - 1);
  function traceUpTo(t) {  // the spray trace until t
    let n = 0;
    while (n < S.trace_t.length && S.trace_t[n] <= t + 1e-12) n++;
    return [0, 1, 2].map(i => S.trace[i].slice(0, n));
  }
  let current = 0;
  // the time cursor: a line over the time plots (moving it redraws nothing of the plots)
  const cursor = document.getElementById("cursor");
  function placeCursor() {
    const areas = Array.from(sig.querySelectorAll(".nsewdrag")).map(e => e.getBoundingClientRect());
    if (!areas.length) return;
    const box = sig.getBoundingClientRect(), a = areas[0], r = sig.layout.xaxis.range;
    const top = Math.min.apply(null, areas.map(b => b.top));
    const bottom = Math.max.apply(null, areas.map(b => b.bottom));
    const x = a.left + a.width * (F.t[current] - r[0]) / (r[1] - r[0]);
    cursor.style.display = x < a.left || x > a.right ? "none" : "block";
    cursor.style.left = (x - box.left) + "px";
    cursor.style.top = (top - box.top) + "px";
    cursor.style.height = (bottom - top) + "px";
  }
  function show(k) {
    k = Math.max(0, Math.min(nF - 1, Math.round(k)));
    current = k;
    const L = F.links[k], p = F.tool[k], pts = F.points[k], on = F.active[k];
    const last = L[0].length - 1, tr = traceUpTo(F.t_sample[k]);
    const pick = want => [0, 1, 2].map(i => pts[i].filter((_, j) => on[j] === want));
    const free = pick(false), hot = pick(true);
    const xyz = i => [L[i], [L[i][last], p[i]], [p[i]], tr[i], free[i], hot[i]];
    Plotly.restyle(robot, {x: xyz(0), y: xyz(1), z: xyz(2)}, [0, 1, 2, 3, 4, 5]);
    placeCursor();
    slider.value = String(k);
    clock.textContent = "t = " + F.t[k].toFixed(3) + " s   λ = " + F.lam[k].toFixed(3) +
      "   ‖p*ref − p‖ = " + F.error_mm[k].toFixed(2) + " mm";
  }
  slider.addEventListener("input", () => { stop(); show(Number(slider.value)); });

  // play at the chosen speed (simulated seconds per second)
  const play = document.getElementById("play"), speed = document.getElementById("speed");
  let timer = null;
  function stop() { if (timer !== null) { cancelAnimationFrame(timer); timer = null; }
    play.textContent = "▶ play"; }
  play.addEventListener("click", () => {
    if (timer !== null) { stop(); return; }
    if (current >= nF - 1) show(0);
    const t0 = performance.now(), k0 = current;
    play.textContent = "❚❚ pause";
    const step = now => {
      const k = k0 + Math.floor((now - t0) / 1000 * Number(speed.value) * F.fps);
      if (k !== current) show(k);
      timer = current < nF - 1 ? requestAnimationFrame(step) : null;
      if (timer === null) stop();
    };
    timer = requestAnimationFrame(step);
  });

  // any logged signal, one pick away
  const select = document.getElementById("pick");
  D.signals.forEach((s, i) => {
    const o = document.createElement("option");
    o.value = String(i);
    o.textContent = s.signal + (s.also ? " (" + s.also + ")" : "") + "  [" + s.shape + "]  " +
      (s.unit || "") + "  every " + s.rate;
    select.appendChild(o);
  });
  function choose(i) {
    const s = D.signals[i], v = series(s);
    const extra = [];
    for (let j = nFixedSig; j < sig.data.length; j++) extra.push(j);
    if (extra.length) Plotly.deleteTraces(sig, extra);
    Plotly.addTraces(sig, v.cols.map((c, j) => ({type: "scatter", mode: "lines",
      line: {width: 1}, name: s.signal + (v.cols.length > 1 ? "[" + j + "]" : ""), x: v.t,
      y: c, xaxis: "x", yaxis: chosen.axis, legend: chosen.legend})));
    const idx = sig.layout.annotations.length - 1;
    Plotly.relayout(sig, {["annotations[" + idx + "].text"]: "signal: " + s.signal +
      (s.unit ? " [" + s.unit + "]" : "")});
  }
  select.addEventListener("change", () => choose(Number(select.value)));

  // a click on a time plot moves the timeline there
  function onClick(ev) {
    if (!ev.points || !ev.points.length) return;
    stop();
    show(Math.round(Number(ev.points[0].x) * F.fps));
  }

  Promise.all([Plotly.newPlot(robot, moving.concat(fixed), robotLayout, {responsive: true}),
    Plotly.newPlot(sig, sigData, sigLayout, {responsive: true})]).then(() => {
    sig.on("plotly_click", onClick);
    sig.on("plotly_relayout", placeCursor);
    window.addEventListener("resize", () => setTimeout(placeCursor, 100));
    const q = D.signals.findIndex(s => s.signal === "robot.q");
    select.value = String(Math.max(q, 0));
    choose(Math.max(q, 0));
    show(0);
    document.body.dataset.ready = "1";
  });
  window.smcosimReplay = {show: show, frame: () => current, data: D, fixedTraces: nFixedSig};
})();

"use strict";
// The NAPS mission replay: plain JavaScript, SVG, no network. The data is the
// JSON of naps_plot::replay::ReplayData (docs/OUTPUT.md, "Mission replay").
// World coordinates are metres, East right and North up; the SVG's y is -North.
(function () {
  const errors = [];
  window.addEventListener("error", (e) => errors.push("error: " + (e.message || e.type)));
  window.addEventListener("unhandledrejection", (e) => errors.push("unhandled rejection: " + e.reason));
  const consoleError = console.error.bind(console);
  console.error = (...args) => {
    errors.push("console.error: " + args.join(" "));
    consoleError(...args);
  };

  const SVGNS = "http://www.w3.org/2000/svg";
  const K95 = Math.sqrt(5.991464547107979); // 95 % ellipse: χ²₂(0.95)
  const $ = (id) => document.getElementById(id);
  const data = JSON.parse($("replay-data").textContent);
  if (data.format !== 1) throw new Error("replay data format " + data.format + ": this page reads format 1");
  const steps = data.steps;
  const nPrior = data.world.prior.length;
  const isTree = data.kind === "tree";
  const maxDrawn = Math.max(1, ...steps.map((s) => s.hyps.length));
  const state = { k: 0, sel: 0, note: "", timer: null };

  // ---------------------------------------------------------------- helpers
  function el(tag, attrs, parent) {
    const e = document.createElementNS(SVGNS, tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    if (parent) parent.appendChild(e);
    return e;
  }
  function html(tag, text, parent, cls) {
    const e = document.createElement(tag);
    if (text !== undefined && text !== null) e.textContent = text;
    if (cls) e.className = cls;
    if (parent) parent.appendChild(e);
    return e;
  }
  function clear(node) {
    while (node.firstChild) node.removeChild(node.firstChild);
  }
  function fmt(x, digits) {
    if (x === null || x === undefined || !Number.isFinite(x)) return "–";
    return x.toFixed(digits);
  }
  const X = (x) => x;
  const Y = (y) => -y;
  // Viridis, five stops: rank 0 (the ML) dark purple, the last yellow.
  const VIRIDIS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
  function rankColor(rank) {
    const t = maxDrawn > 1 ? Math.min(1, rank / (maxDrawn - 1)) : 0;
    const f = t * (VIRIDIS.length - 1);
    const i = Math.min(VIRIDIS.length - 2, Math.floor(f));
    const u = f - i;
    const c = VIRIDIS[i].map((a, j) => Math.round(a + u * (VIRIDIS[i + 1][j] - a)));
    return `rgb(${c[0]},${c[1]},${c[2]})`;
  }
  // The 95 % ellipse of N((x, y), [[sxx, sxy], [sxy, syy]]) as an SVG <ellipse>.
  function ellipse(x, y, sxx, sxy, syy, attrs, parent) {
    const a = 0.5 * (sxx + syy);
    const b = Math.sqrt(Math.max(0, 0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy));
    const rx = K95 * Math.sqrt(Math.max(0, a + b));
    const ry = K95 * Math.sqrt(Math.max(0, a - b));
    const deg = (0.5 * Math.atan2(2 * sxy, sxx - syy) * 180) / Math.PI;
    const e = el("ellipse", Object.assign({ cx: X(x), cy: Y(y), rx: Math.max(rx, 1e-3), ry: Math.max(ry, 1e-3) }, attrs), parent);
    e.setAttribute("transform", `rotate(${-deg} ${X(x)} ${Y(y)})`);
    return e;
  }
  // A point of the robot frame of `pose` in the world.
  function toWorld(pose, px, py) {
    const c = Math.cos(pose[2]), s = Math.sin(pose[2]);
    return [pose[0] + c * px - s * py, pose[1] + s * px + c * py];
  }
  // The footprint of a step, seen from `pose`: one subpath per sweep.
  function footprintPath(pose, sweeps) {
    const R = data.sensor.range, A = data.sensor.half_angle, n = 16;
    let d = "";
    for (const [ax, ay] of sweeps) {
      const pts = [[ax, ay]];
      for (let i = 0; i <= n; i++) {
        const b = -A + (2 * A * i) / n;
        pts.push([ax + R * Math.cos(b), ay + R * Math.sin(b)]);
      }
      d += pts.map((p, i) => {
        const w = toWorld(pose, p[0], p[1]);
        return (i ? "L" : "M") + X(w[0]).toFixed(3) + " " + Y(w[1]).toFixed(3);
      }).join("") + "Z";
    }
    return d;
  }
  // Where detection `d` points, seen from `pose`.
  function detectionAt(pose, d, sweeps) {
    const apex = sweeps[Math.min(d.sweep, sweeps.length - 1)] || [0, 0];
    const sensor = toWorld(pose, apex[0], apex[1]);
    const b = pose[2] + d.bearing;
    return [sensor[0] + d.range * Math.cos(b), sensor[1] + d.range * Math.sin(b)];
  }
  function polyline(points) {
    return points.map((p) => X(p[0]).toFixed(3) + "," + Y(p[1]).toFixed(3)).join(" ");
  }
  // Why the true history was lost (the tree's rule), after "lost at step K".
  function lostWhy() {
    const w = data.true_lost_why;
    return w && w.step === data.true_lost_step ? `: ${w.detail}` : "";
  }
  function featureName(f) {
    return f < nPrior ? `a-priori ${f}` : `created #${f}`;
  }
  // Feature f of h's map as [f, x, y, σxx, σxy, σyy]; an a-priori feature
  // the data leaves out is still its a-priori Gaussian.
  function featureOf(h, f) {
    const e = h.features.find((row) => row[0] === f);
    if (e) return e;
    return f < nPrior ? [f, ...data.world.prior[f]] : null;
  }

  // ------------------------------------------------------------ the frame
  const svg = $("map");
  const points = [];
  for (const p of data.world.prior) points.push([p[0] - 3 * Math.sqrt(p[2]), p[1] - 3 * Math.sqrt(p[4])], [p[0] + 3 * Math.sqrt(p[2]), p[1] + 3 * Math.sqrt(p[4])]);
  for (const p of data.world.truth || []) points.push(p);
  for (const p of data.world.survey) points.push(p);
  points.push(data.world.nominal_start);
  // Fit the view to everything drawn: every hypothesis' 95 % ellipse at
  // every step (the start's among them), the true poses and detections.
  for (const s of steps) {
    if (s.true_pose) points.push(s.true_pose);
    for (const h of s.hyps) {
      const ex = K95 * Math.sqrt(Math.max(0, h.cov[0])), ey = K95 * Math.sqrt(Math.max(0, h.cov[2]));
      if (Number.isFinite(ex) && Number.isFinite(ey)) points.push([h.pose[0] - ex, h.pose[1] - ey], [h.pose[0] + ex, h.pose[1] + ey]);
    }
  }
  const xs = points.map((p) => p[0]), ys = points.map((p) => p[1]);
  const pad = 2;
  const x0 = Math.min(...xs) - pad, x1 = Math.max(...xs) + pad, y0 = Math.min(...ys) - pad, y1 = Math.max(...ys) + pad;
  const span = Math.max(x1 - x0, y1 - y0);
  const unit = span / 100; // marker sizes, metres
  svg.setAttribute("viewBox", `${x0} ${-y1} ${x1 - x0} ${y1 - y0}`);
  svg.setAttribute("font-size", (1.6 * unit).toFixed(3));

  // Label boxes already placed (SVG coordinates), so that no two overlap.
  const labelBoxes = [];
  const fontSize = 1.6 * unit;
  function boxOf(x, y, text, anchorEnd) {
    const w = 0.62 * fontSize * text.length;
    const left = anchorEnd ? x - w : x;
    return [left, y - fontSize, left + w, y + 0.25 * fontSize];
  }
  function overlaps(b) {
    return labelBoxes.some((o) => b[0] < o[2] && o[0] < b[2] && b[1] < o[3] && o[1] < b[3]);
  }
  // A label near (x, y) at the first of a few offsets where it overlaps no other.
  function placeLabel(x, y, text, cls, parent, temporary) {
    const d = 1.2 * unit, v = 2.4 * unit;
    const tries = [[d, v, false], [-d, v, true], [d, -v, false], [-d, -v, true], [d, 2 * v, false], [-d, 2 * v, true], [d, -2 * v, false]];
    let pick = tries[0];
    for (const t of tries) {
      if (!overlaps(boxOf(x + t[0], y + t[1], text, t[2]))) { pick = t; break; }
    }
    const box = boxOf(x + pick[0], y + pick[1], text, pick[2]);
    labelBoxes.push(box);
    if (temporary) temporary.push(box);
    const t = el("text", { class: cls, x: x + pick[0], y: y + pick[1] }, parent);
    if (pick[2]) t.setAttribute("text-anchor", "end");
    t.textContent = text;
    return t;
  }

  function drawStatic() {
    const g = $("layer-static");
    el("polyline", { class: "survey", points: polyline(data.world.survey) }, g);
    data.world.prior.forEach((p, k) => {
      ellipse(p[0], p[1], p[2], p[3], p[4], { class: "prior" }, g);
      el("circle", { class: "prior-mean", cx: X(p[0]), cy: Y(p[1]), r: 0.35 * unit }, g);
      const t = el("text", { class: "label", x: X(p[0]) + 0.8 * unit, y: Y(p[1]) - 0.8 * unit }, g);
      t.textContent = String(k);
      labelBoxes.push(boxOf(X(p[0]) + 0.8 * unit, Y(p[1]) - 0.8 * unit, String(k), false));
    });
    (data.world.truth || []).forEach((p) => el("circle", { class: "true-feature", cx: X(p[0]), cy: Y(p[1]), r: 0.5 * unit }, g));
    const target = data.world.target;
    const tp = data.world.truth && target !== null ? data.world.truth[target] : target !== null ? data.world.prior[target] : null;
    if (tp) {
      el("circle", { class: "target", cx: X(tp[0]), cy: Y(tp[1]), r: 1.6 * unit }, g);
      el("path", { class: "target", d: `M${X(tp[0]) - 1.6 * unit} ${Y(tp[1])}h${3.2 * unit}M${X(tp[0])} ${Y(tp[1]) - 1.6 * unit}v${3.2 * unit}` }, g);
    }
  }

  // ------------------------------------------------------------ one step
  // The selected hypothesis' ancestry: its rank at every step up to k.
  function lineage(k, rank) {
    const out = [];
    let r = rank;
    for (let t = k; t >= 0 && r !== null && r !== undefined; t--) {
      const h = steps[t].hyps[r];
      if (!h) break;
      out.push(h.pose);
      r = h.parent;
    }
    return out.reverse();
  }

  function drawMap() {
    const s = steps[state.k];
    const h = s.hyps[state.sel];
    const fp = $("layer-footprint"), paths = $("layer-paths"), ev = $("layer-evidence");
    const hyps = $("layer-hyps"), dets = $("layer-detections"), truth = $("layer-truth");
    const plan = $("layer-plan");
    const cloud = $("layer-particles");
    [fp, paths, ev, cloud, hyps, dets, truth, plan].forEach(clear);
    // The active planner's decision before this step: every candidate leg from the ML position.
    if (s.plan) {
      s.plan.candidates.forEach((c, i) => {
        const chosen = i === s.plan.chosen ? " plan-chosen" : "";
        const pts = [s.plan.origin, ...c.path];
        const line = el("polyline", { class: "plan-leg" + chosen, points: polyline(pts), "data-leg": c.label, "data-value": c.value }, plan);
        const title = el("title", {}, line);
        title.textContent = `${c.label}: value ${fmt(c.value, 3)} (detection ${fmt(c.detection, 2)}, miss ${fmt(c.miss, 2)})`;
        const end = pts[pts.length - 1];
        const t = el("text", { class: "plan-label" + chosen, x: X(end[0]) + 0.6 * unit, y: Y(end[1]) }, plan);
        t.textContent = `${c.label} ${fmt(c.value, 2)}`;
      });
    }
    // A particle filter's whole cloud: a dot per particle, its opacity
    // growing with its weight (relative to the heaviest).
    const ps = s.particles || [];
    const wMax = Math.max(0, ...ps.map((p) => p[3]));
    for (const [x, y, , w] of ps) {
      const o = wMax > 0 ? 0.15 + 0.85 * (w / wMax) : 0.5;
      el("circle", { class: "particle", cx: X(x), cy: Y(y), r: 0.45 * unit, "fill-opacity": o.toFixed(3) }, cloud);
    }
    // The swept area filled (one path: overlapping sweeps fill once), the
    // last sweep — the end pose's sector — outlined.
    const lastSweep = s.sweeps.slice(-1);
    if (s.true_pose) {
      el("path", { class: "footprint", d: footprintPath(s.true_pose, s.sweeps) }, fp);
      el("path", { class: "footprint-edge", d: footprintPath(s.true_pose, lastSweep) }, fp);
    }
    if (h) {
      el("path", { class: "footprint-sel", d: footprintPath(h.pose, s.sweeps) }, fp);
      el("path", { class: "footprint-sel-edge", d: footprintPath(h.pose, lastSweep) }, fp);
    }
    const past = steps.slice(0, state.k + 1);
    const truePath = [data.world.true_start, ...past.map((t) => t.true_pose)].filter((p) => p);
    if (truePath.length > 1) el("polyline", { class: "path-true", points: polyline(truePath) }, paths);
    el("polyline", { class: "path-ml", points: polyline([data.world.nominal_start, ...past.map((t) => t.hyps[0].pose)]) }, paths);
    if (h && state.sel > 0) el("polyline", { class: "path-sel", points: polyline(lineage(state.k, state.sel)) }, paths);
    // Every live hypothesis, the ML drawn last (on top).
    for (let i = s.hyps.length - 1; i >= 0; i--) {
      const hy = s.hyps[i];
      const color = rankColor(hy.rank);
      const g = el("g", { class: "hyp" + (hy.is_true ? " is-true" : "") + (i === state.sel ? " sel" : ""), "data-rank": hy.rank }, hyps);
      ellipse(hy.pose[0], hy.pose[1], hy.cov[0], hy.cov[1], hy.cov[2], { stroke: color, fill: color }, g);
      const tip = toWorld(hy.pose, 2.2 * unit, 0);
      el("line", { x1: X(hy.pose[0]), y1: Y(hy.pose[1]), x2: X(tip[0]), y2: Y(tip[1]), stroke: color }, g);
      const title = el("title", {}, g);
      title.textContent = `rank ${hy.rank}${hy.is_true ? " (true history)" : ""}: score ${fmt(hy.score, 3)}`;
      g.addEventListener("click", () => select(hy.rank));
      if (hy.is_true) el("circle", { class: "true-ring", cx: X(hy.pose[0]), cy: Y(hy.pose[1]), r: 2.6 * unit }, truth);
    }
    if (h) {
      // Its map, and the features behind its C_neg, shaded by P_f.
      for (const f of h.features) ellipse(f[1], f[2], f[3], f[4], f[5], { class: "feature-est" }, ev);
      // The step's labels are placed clear of the feature numbers and of each other.
      const placed = [];
      for (const [f, p] of h.evidence || []) {
        const e = featureOf(h, f);
        if (!e) continue;
        ellipse(e[1], e[2], e[3], e[4], e[5], { class: "evidence", "fill-opacity": (0.12 + 0.55 * p).toFixed(3), "data-feature": f }, ev);
        placeLabel(X(e[1]), Y(e[2]), `P_f=${p.toFixed(2)}`, "evidence-label", ev, placed);
      }
      for (const b of placed) labelBoxes.splice(labelBoxes.indexOf(b), 1);
      // Detections as it sees them, and what it assigned each to.
      s.detections.forEach((d, j) => {
        const p = detectionAt(h.pose, d, s.sweeps);
        const a = h.assoc[j];
        if (a && a[1] === 0) {
          const e = featureOf(h, a[0]);
          if (e) el("line", { class: "assign", x1: X(p[0]), y1: Y(p[1]), x2: X(e[1]), y2: Y(e[2]) }, dets);
        }
        el("circle", { class: a && a[1] === 1 ? "created" : "detection", cx: X(p[0]), cy: Y(p[1]), r: 0.55 * unit }, dets);
      });
    }
    if (s.true_pose) {
      for (const d of s.detections) {
        const p = detectionAt(s.true_pose, d, s.sweeps);
        el("circle", { class: "detection-true", cx: X(p[0]), cy: Y(p[1]), r: 0.9 * unit }, truth);
      }
      const [x, y, th] = s.true_pose;
      const tri = [toWorld(s.true_pose, 1.8 * unit, 0), toWorld(s.true_pose, -1.1 * unit, 1.0 * unit), toWorld(s.true_pose, -1.1 * unit, -1.0 * unit)];
      el("polygon", { class: "truth-pose", points: polyline(tri), "data-heading": th.toFixed(3), "data-at": `${x},${y}` }, truth);
    }
  }

  function drawPanel() {
    const s = steps[state.k];
    $("step-label").textContent = `step ${s.step} / ${steps[steps.length - 1].step}`;
    const info = $("step-info");
    clear(info);
    const drawn = s.hyps.length;
    const alive = isTree ? `${s.alive} hypotheses alive` : data.kind === "particles" ? `${s.alive} particles (dots: the cloud, opacity by weight; the best drawn with its ellipse)` : "one estimate";
    const truthNote = s.true_rank !== null ? `the true history is at rank ${s.true_rank}`
      : data.true_lost_step !== null ? `the true history was lost at step ${data.true_lost_step}${lostWhy()}` : "the true history is not alive";
    html("div", `${s.seeking ? "seeking the target" : "surveying"} · ${alive} · ${s.detections.length} detection(s) · ${truthNote}`, info);
    if (state.note) html("div", state.note, info, "note");
    // The planner's decision: region mass, each candidate's value and the parts of its gap.
    const planInfo = $("plan-info");
    clear(planInfo);
    if (s.plan) {
      const p = s.plan;
      const verdict = p.seek ? `seek (${p.seek})` : `fly ${p.candidates[p.chosen] ? p.candidates[p.chosen].label : "–"}`;
      html("div", `planner: P(target within d_s of the ML estimate) = ${fmt(p.region_mass, 3)} · ${verdict}`, planInfo);
      if (p.candidates.length > 0) {
        const table = html("table", null, planInfo);
        const head = html("tr", null, table);
        for (const c of ["leg", "value", "detection", "miss"]) html("th", c, head);
        p.candidates.forEach((c, i) => {
          const tr = html("tr", null, table, "plan-row" + (i === p.chosen ? " plan-chosen" : ""));
          html("td", c.label, tr);
          for (const [v, d] of [[c.value, 3], [c.detection, 2], [c.miss, 2]]) html("td", fmt(v, d), tr);
        });
      }
    }
    // The list of hypotheses.
    const list = $("hyp-list");
    clear(list);
    const table = html("table", null, list);
    const head = html("tr", null, table);
    for (const c of ["rank", "score", "D", "N_f", "C_neg", "ΣC_neg", "parent"]) html("th", c, head);
    for (const hy of s.hyps) {
      const tr = html("tr", null, table, "row" + (hy.rank === state.sel ? " sel" : ""));
      const td = html("td", null, tr);
      const dot = html("span", null, td, "dot");
      dot.style.background = rankColor(hy.rank);
      td.appendChild(document.createTextNode(String(hy.rank)));
      if (hy.is_true) html("span", "true", td, "tag tag-true");
      for (const [v, d] of [[hy.score, 2], [hy.last[0], 2], [hy.last[1], 0], [hy.last[2], 3], [hy.total[2], 2]]) html("td", fmt(v, d), tr);
      html("td", hy.parent === null ? "–" : String(hy.parent), tr);
      tr.addEventListener("click", () => select(hy.rank));
    }
    if (drawn === 0) html("p", "no estimate at this step", list, "note");
    drawSelected();
  }

  function drawSelected() {
    const s = steps[state.k];
    const h = s.hyps[state.sel];
    const box = $("selected");
    clear(box);
    if (!h) return;
    $("selected-title").textContent = `Selected: rank ${h.rank}` + (h.is_true ? " — the true association history" : "");
    const lambda = data.match_weight;
    const t = html("table", null, box);
    const hr = html("tr", null, t);
    for (const c of ["term", "this step", "cumulative"]) html("th", c, hr);
    const rows = [["D (Mahalanobis distance)", h.last[0], h.total[0]], [`λ·N_f (λ = ${lambda})`, lambda * h.last[1], lambda * h.total[1]],
      ["C_neg (negative information)", h.last[2], h.total[2]],
      ["−D + λ·N_f + C_neg", -h.last[0] + lambda * h.last[1] + h.last[2], -h.total[0] + lambda * h.total[1] + h.total[2]]];
    for (const [name, a, b] of rows) {
      const tr = html("tr", null, t);
      html("td", name, tr);
      html("td", fmt(a, 3), tr);
      html("td", fmt(b, 3), tr);
    }
    const by = { pos: "−ΣD + λ·ΣN_f", naps: "−ΣD + λ·ΣN_f + ΣC_neg", ums: "−ΣD + λ·ΣN_f + this step's C_neg",
      nn: "−ΣD + λ·ΣN_f", jcbb: "−ΣD + λ·ΣN_f", pf: "ln of its normalised weight", pf_naps: "ln of its normalised weight" }[data.estimator];
    html("p", `ranked by its score ${fmt(h.score, 3)}` + (by ? ` = ${by} (${data.estimator})` : ` (${data.estimator})`), box, "note");
    // The evidence: what it expected in the footprint and did not see.
    html("h2", "Negative information of this step", box);
    if (!h.evidence) {
      html("p", data.evidence_unavailable || "not available", box, "note");
    } else if (h.evidence.length === 0) {
      html("p", "no feature of its map was in the footprint unmatched: C_neg = 0", box, "note");
    } else {
      const et = html("table", null, box);
      const eh = html("tr", null, et);
      for (const c of ["feature", "P_f", "v̂", "ln(1 − v̂·P_f)", "in view"]) html("th", c, eh);
      let sum = 0;
      for (const [f, p, v, term, inView] of h.evidence) {
        const tr = html("tr", null, et, "ev-row");
        html("td", featureName(f), tr);
        html("td", fmt(p, 3), tr);
        html("td", fmt(v, 3), tr);
        html("td", fmt(term, 4), tr);
        html("td", inView ? "yes" : "edge", tr);
        sum += term;
      }
      const tr = html("tr", null, et);
      html("td", "sum", tr);
      html("td", "", tr);
      html("td", "", tr);
      html("td", fmt(sum, 4), tr);
      html("td", "", tr);
      html("p", `the features it placed in the footprint and did not match: each costs ln(1 − v̂·P_f); their sum is its C_neg of the step (${fmt(h.last[2], 4)})`, box, "note");
    }
    // Its associations of the step.
    if (s.detections.length) {
      html("h2", "Detections of this step, as it assigned them", box);
      const dt = html("table", null, box);
      const dh = html("tr", null, dt);
      for (const c of ["#", "range", "bearing", "assigned to", "true source"]) html("th", c, dh);
      s.detections.forEach((d, j) => {
        const tr = html("tr", null, dt);
        const a = h.assoc[j];
        html("td", String(j), tr);
        html("td", fmt(d.range, 2), tr);
        html("td", fmt((d.bearing * 180) / Math.PI, 2) + "°", tr);
        html("td", a ? (a[1] ? `new feature #${a[0]}` : featureName(a[0])) : "–", tr);
        html("td", d.source === null ? "clutter / unknown" : `feature ${d.source}`, tr);
      });
    }
  }

  function render() {
    drawMap();
    drawPanel();
  }

  // ---------------------------------------------------------- navigation
  // Moving from step k to k2, the selection follows its lineage: forward to
  // its best-ranked child, backward to its parent.
  function follow(k, rank, k2) {
    if (!isTree) return { rank: 0, note: "" };
    let r = rank;
    if (k2 > k) {
      for (let t = k + 1; t <= k2; t++) {
        const children = steps[t].hyps.filter((h) => h.parent === r);
        if (!children.length) return { rank: 0, note: `the selected hypothesis left no child at step ${steps[t].step}: showing the ML` };
        r = children[0].rank;
      }
    } else {
      for (let t = k; t > k2; t--) {
        const p = steps[t].hyps[r] ? steps[t].hyps[r].parent : null;
        if (p === null || p === undefined) return { rank: 0, note: "" };
        r = p;
      }
    }
    return { rank: r, note: "" };
  }
  function setStep(k2) {
    k2 = Math.max(0, Math.min(steps.length - 1, k2 | 0));
    const f = follow(state.k, state.sel, k2);
    state.k = k2;
    state.sel = Math.min(f.rank, Math.max(0, steps[k2].hyps.length - 1));
    state.note = f.note;
    $("slider").value = String(k2);
    render();
  }
  function select(rank) {
    state.sel = rank;
    state.note = "";
    render();
  }
  function play() {
    if (state.timer !== null) {
      clearInterval(state.timer);
      state.timer = null;
      $("play").innerHTML = "&#9654; play";
      return;
    }
    if (state.k >= steps.length - 1) setStep(0);
    $("play").innerHTML = "&#10074;&#10074; pause";
    state.timer = setInterval(() => {
      if (state.k >= steps.length - 1) return play();
      setStep(state.k + 1);
    }, 300);
  }

  // ---------------------------------------------------------- self-test
  // #selftest: step the slider through every step, click every hypothesis,
  // and compare what is drawn with the data; the verdict goes into the DOM.
  function selftest() {
    const problems = [];
    const drawnPerStep = [];
    let clicks = 0, evidenceRows = 0, planSteps = 0, legsDrawn = 0;
    const slider = $("slider");
    for (let k = 0; k < steps.length; k++) {
      slider.value = String(k);
      slider.dispatchEvent(new Event("input", { bubbles: true }));
      const s = steps[k];
      if (state.k !== k) problems.push(`slider at ${k}, page at ${state.k}`);
      const drawn = document.querySelectorAll("#layer-hyps .hyp").length;
      drawnPerStep.push(drawn);
      if (drawn !== s.hyps.length) problems.push(`step ${s.step}: ${drawn} hypotheses drawn, the data has ${s.hyps.length}`);
      if (isTree && drawn !== s.alive) problems.push(`step ${s.step}: ${drawn} drawn, ${s.alive} alive`);
      // The planner's legs: one drawn and one listed per candidate, the chosen one marked once.
      const want = s.plan ? s.plan.candidates.length : 0;
      const legs = document.querySelectorAll("#layer-plan .plan-leg").length;
      const planRows = document.querySelectorAll("#plan-info tr.plan-row").length;
      const chosenDrawn = document.querySelectorAll("#layer-plan polyline.plan-chosen").length;
      const chosenWant = s.plan && s.plan.chosen !== null && s.plan.chosen !== undefined ? 1 : 0;
      if (legs !== want || planRows !== want || chosenDrawn !== chosenWant) {
        problems.push(`step ${s.step}: ${want} candidate legs, ${legs} drawn, ${planRows} listed, ${chosenDrawn} marked chosen (want ${chosenWant})`);
      }
      if (s.plan) planSteps++;
      legsDrawn += legs;
      const dots = document.querySelectorAll("#layer-particles .particle").length;
      const cloudWanted = data.kind === "particles" ? s.alive : 0;
      if (dots !== cloudWanted || (s.particles || []).length !== cloudWanted) problems.push(`step ${s.step}: ${dots} particles drawn, ${(s.particles || []).length} in the data, ${cloudWanted} expected`);
      const rows = document.querySelectorAll("#hyp-list tr.row").length;
      if (rows !== s.hyps.length) problems.push(`step ${s.step}: ${rows} rows listed, ${s.hyps.length} in the data`);
      for (let i = 0; i < s.hyps.length; i++) {
        const g = document.querySelector(`#layer-hyps .hyp[data-rank="${i}"] ellipse`);
        if (!g) {
          problems.push(`step ${s.step}: no hypothesis ${i} to click`);
          continue;
        }
        g.dispatchEvent(new MouseEvent("click", { bubbles: true }));
        clicks++;
        if (state.sel !== i) problems.push(`step ${s.step}: clicked ${i}, selected ${state.sel}`);
        const want = (s.hyps[i].evidence || []).length;
        const listed = document.querySelectorAll("#selected tr.ev-row").length;
        const shaded = document.querySelectorAll("#layer-evidence .evidence").length;
        if (listed !== want || shaded !== want) problems.push(`step ${s.step}, hypothesis ${i}: ${want} C_neg terms, ${listed} listed, ${shaded} drawn`);
        evidenceRows += listed;
        if (document.querySelectorAll("#layer-detections circle").length !== s.detections.length) problems.push(`step ${s.step}, hypothesis ${i}: detections drawn ≠ ${s.detections.length}`);
      }
      if (problems.length > 20) break;
    }
    // The buttons work: play starts a timer, a second press stops it.
    $("play").click();
    if (state.timer === null) problems.push("play did not start");
    $("play").click();
    if (state.timer !== null) problems.push("pause did not stop");
    const ok = problems.length === 0 && errors.length === 0;
    const out = $("selftest");
    out.textContent = `selftest: ${ok ? "PASS" : "FAIL"} steps=${steps.length} hypotheses=${drawnPerStep.reduce((a, b) => a + b, 0)} clicks=${clicks} evidence_rows=${evidenceRows} plan_steps=${planSteps} legs=${legsDrawn}`
      + [...problems, ...errors].map((p) => "\n" + p).join("");
    out.className = ok ? "pass" : "fail";
    out.dataset.drawn = drawnPerStep.join(",");
    out.hidden = false;
  }

  // ---------------------------------------------------------------- start
  function start() {
    const src = data.source;
    $("title").textContent = data.title;
    const where = src.kind === "simulated" ? `simulated mission ${src.mission} of seed ${src.seed} (configuration ${src.config})` : src.kind;
    const o = data.outcome;
    $("summary").textContent = `${data.estimator} · ${where} · ${o.success ? "success" : "failure"}: final distance ${fmt(o.final_distance, 2)} m (success radius ${o.success_radius} m), ended ${o.ending} after ${o.steps} steps (${o.seek_steps} seeking)`;
    $("slider").max = String(Math.max(0, steps.length - 1));
    $("slider").addEventListener("input", (e) => setStep(Number(e.target.value)));
    $("prev").addEventListener("click", () => setStep(state.k - 1));
    $("next").addEventListener("click", () => setStep(state.k + 1));
    $("play").addEventListener("click", play);
    $("select-true").addEventListener("click", () => {
      const r = steps[state.k].true_rank;
      if (r !== null && r < steps[state.k].hyps.length) select(r);
      else {
        state.note = data.true_lost_step !== null ? `the true history was lost at step ${data.true_lost_step}${lostWhy()}` : "the true history is not drawn at this step";
        render();
      }
    });
    document.addEventListener("keydown", (e) => {
      if (e.key === "ArrowRight") setStep(state.k + 1);
      else if (e.key === "ArrowLeft") setStep(state.k - 1);
      else if (e.key === " ") { e.preventDefault(); play(); }
    });
    drawStatic();
    if (!steps.length) {
      $("step-info").textContent = "the mission has no step";
      return;
    }
    // #selftest, #step=K (1-based), #hyp=R, in any combination: "#selftest&step=30&hyp=2".
    const params = new Map(location.hash.replace(/^#/, "").split("&").filter((p) => p).map((p) => p.split("=")));
    state.k = 0;
    render();
    if (params.has("selftest")) selftest();
    const k = params.has("step") ? steps.findIndex((s) => s.step === Number(params.get("step"))) : 0;
    state.k = k >= 0 ? k : 0;
    const r = params.has("hyp") ? Number(params.get("hyp")) : 0;
    state.sel = Math.max(0, Math.min(steps[state.k].hyps.length - 1, r));
    state.note = "";
    $("slider").value = String(state.k);
    render();
  }
  start();
})();

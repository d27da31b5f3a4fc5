// wip-report: 3-D animation of the wheeled inverted pendulum on a 2-D canvas.
// Own perspective projection, back-face culling and the painter's algorithm;
// no libraries. Data: the JSON in <script id="wip-data">. State for tests and
// the console: window.__wipAnim (time, frame, playing, speed, mode, ghost).
// URL options: ?autoplay=1, ?t=SECONDS, ?camera=follow, ?speed=2.
(function () {
  'use strict';
  var data = JSON.parse(document.getElementById('wip-data').textContent);
  var canvas = document.getElementById('anim');
  if (!canvas || !canvas.getContext) { return; }
  var ctx = canvas.getContext('2d');
  var W = canvas.width, H = canvas.height;
  var dpr = window.devicePixelRatio || 1;
  if (dpr !== 1) {
    // Sharp on high-density screens: a larger backing store, same CSS size.
    canvas.style.width = W + 'px'; canvas.style.height = H + 'px';
    canvas.width = Math.round(W * dpr); canvas.height = Math.round(H * dpr);
  }
  var BG = '#f4f7fb';
  var plan = data.plan, tracks = data.tracks || [], wps = data.waypoints || [];
  var sc = data.scale || 1;
  var rw = data.robot.rw * sc, dw = data.robot.dw * sc, bb = data.robot.b * sc;
  var robotH = rw + 2 * bb;

  // Time range over all runs.
  var runs = [plan].concat(tracks);
  var t0 = Infinity, t1 = -Infinity;
  runs.forEach(function (r) {
    var t = r.frames.t;
    if (t.length) { t0 = Math.min(t0, t[0]); t1 = Math.max(t1, t[t.length - 1]); }
  });
  if (!isFinite(t0)) { t0 = 0; t1 = 1; }
  if (t1 <= t0) { t1 = t0 + 1e-9; }

  var box = data.box;
  var cx = 0.5 * (box[0] + box[1]), cy = 0.5 * (box[2] + box[3]);
  var ext = Math.max(box[1] - box[0], box[3] - box[2], 1e-3);

  var params = new URLSearchParams(window.location.search);
  var S = {
    time: t0, frame: 0, playing: false, speed: 1, mode: 'orbit',
    ghost: tracks.length ? 0 : -1, yaw: -2.3, pitch: 0.62, zoom: 1, yawOffset: 0.6,
    t0: t0, t1: t1, scale: sc
  };
  window.__wipAnim = S;

  // --- small vector helpers -------------------------------------------------
  function add(a, b) { return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]; }
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function mul(a, s) { return [a[0] * s, a[1] * s, a[2] * s]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) {
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  }
  function norm(a) { var l = Math.sqrt(dot(a, a)) || 1; return mul(a, 1 / l); }
  function axpy() { // sum of (vector, weight) pairs after a base point
    var p = arguments[0].slice();
    for (var i = 1; i < arguments.length; i += 2) {
      p[0] += arguments[i][0] * arguments[i + 1];
      p[1] += arguments[i][1] * arguments[i + 1];
      p[2] += arguments[i][2] * arguments[i + 1];
    }
    return p;
  }

  // --- sampling: linear interpolation between the embedded frames ------------
  function sample(run, t) {
    var ts = run.frames.t, qs = run.frames.q, n = ts.length;
    if (!n) { return null; }
    if (t <= ts[0]) { return qs[0]; }
    if (t >= ts[n - 1]) { return qs[n - 1]; }
    var lo = 0, hi = n - 1;
    while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (ts[mid] <= t) { lo = mid; } else { hi = mid; } }
    var w = (t - ts[lo]) / ((ts[hi] - ts[lo]) || 1), a = qs[lo], b = qs[hi], q = [];
    for (var i = 0; i < a.length; i++) { q.push(a[i] + w * (b[i] - a[i])); }
    return q;
  }

  // --- camera ---------------------------------------------------------------
  var FOV = 50 * Math.PI / 180;
  var fpx = 0.5 * H / Math.tan(0.5 * FOV);
  function basis(yaw, pitch) {
    var dir = [Math.cos(pitch) * Math.cos(yaw), Math.cos(pitch) * Math.sin(yaw), Math.sin(pitch)];
    var f = mul(dir, -1), r = norm(cross(f, [0, 0, 1]));
    return { dir: dir, f: f, r: r, u: cross(r, f) };
  }
  // Where the scene must be seen: the canvas less a border, below the HUD
  // (its box is drawn over the scene) and above the scale note.
  var HUD = { l: 8, t: 8, r: 368, b: 8 + (tracks.length ? 66 : 48) };
  var VIEW = { l: 10, r: W - 10, t: HUD.b + 6, b: H - 26 };
  // The scene's hull: the route's box widened by the robot's footprint and
  // raised to the robot's and the waypoint posts' height.
  var foot = Math.max(1.2 * dw, rw + bb);
  var zTop = Math.max(robotH, 1.1 * robotH + 0.02 * ext);
  var hull = [];
  [box[0] - foot, box[1] + foot].forEach(function (x) {
    [box[2] - foot, box[3] + foot].forEach(function (y) {
      hull.push([x, y, 0], [x, y, zTop]);
    });
  });
  // The orbit camera frames the hull: the nearest distance at which every
  // corner projects into VIEW, the target moved across the view so that the
  // hull is centred in it. Wherever the robot is (the first frame included),
  // it is inside the hull, so it is drawn whole.
  var fitted = { key: null };
  function fitOrbit(yaw, pitch) {
    var key = yaw + ',' + pitch;
    if (fitted.key === key) { return fitted; }
    var B = basis(yaw, pitch), target = [cx, cy, 0.5 * zTop], dist = ext;
    // VIEW's reach from the canvas centre (px; y up): right, left, up, down.
    var right = VIEW.r - 0.5 * W, left = 0.5 * W - VIEW.l, up = 0.5 * H - VIEW.t, down = VIEW.b - 0.5 * H;
    for (var pass = 0; pass < 6; pass++) {
      var cam = hull.map(function (p) { var d = sub(p, target); return [dot(d, B.r), dot(d, B.u), dot(d, B.f)]; });
      // fpx·x/(dist + z) ≤ reach  ⇔  dist ≥ fpx·|x|/reach − z.
      dist = 0;
      cam.forEach(function (c) {
        dist = Math.max(dist, fpx * c[0] / (c[0] > 0 ? right : -left) - c[2],
          fpx * c[1] / (c[1] > 0 ? up : -down) - c[2], 0.05 * ext - c[2]);
      });
      var lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
      cam.forEach(function (c) {
        for (var k = 0; k < 2; k++) {
          var s = fpx * c[k] / (dist + c[2]);
          lo[k] = Math.min(lo[k], s); hi[k] = Math.max(hi[k], s);
        }
      });
      // Off VIEW's centre by (ox, oy) px: move the target so as to remove it.
      var ox = 0.5 * (lo[0] + hi[0]) - 0.5 * (right - left), oy = 0.5 * (lo[1] + hi[1]) - 0.5 * (up - down);
      target = axpy(target, B.r, ox * dist / fpx, B.u, oy * dist / fpx);
    }
    fitted = { key: key, target: target, dist: dist };
    return fitted;
  }
  function camera(q) {
    var target, dist, yaw, pitch = S.pitch;
    if (S.mode === 'follow' && q) {
      target = [q[0], q[1], 0.5 * robotH];
      dist = 7 * robotH * S.zoom;
      yaw = q[2] + Math.PI + S.yawOffset;
    } else {
      var fit = fitOrbit(S.yaw, pitch);
      target = fit.target;
      dist = fit.dist * S.zoom;
      yaw = S.yaw;
    }
    var B = basis(yaw, pitch);
    return { eye: add(target, mul(B.dir, dist)), f: B.f, r: B.r, u: B.u, fpx: fpx, near: 1e-3 * dist };
  }
  function toCam(c, p) { var d = sub(p, c.eye); return [dot(d, c.r), dot(d, c.u), dot(d, c.f)]; }
  function proj(c, pc) { return [0.5 * W + c.fpx * pc[0] / pc[2], 0.5 * H - c.fpx * pc[1] / pc[2]]; }

  // A polyline in world space, clipped at the near plane.
  function polyline(c, pts, style, width, dash) {
    ctx.beginPath();
    ctx.strokeStyle = style; ctx.lineWidth = width; ctx.setLineDash(dash || []);
    var prev = null, drawnPrev = false;
    for (var i = 0; i < pts.length; i++) {
      var cur = toCam(c, pts[i]);
      if (prev) {
        var a = prev, b = cur, visible = true;
        if (a[2] < c.near && b[2] < c.near) { visible = false; }
        else if (a[2] < c.near || b[2] < c.near) {
          var s = (c.near - a[2]) / (b[2] - a[2]);
          var m = [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), c.near];
          if (a[2] < c.near) { a = m; drawnPrev = false; } else { b = m; }
        }
        if (visible) {
          var pa = proj(c, a), pb = proj(c, b);
          if (!drawnPrev) { ctx.moveTo(pa[0], pa[1]); }
          ctx.lineTo(pb[0], pb[1]);
          drawnPrev = cur[2] >= c.near;
        } else { drawnPrev = false; }
      }
      prev = cur;
    }
    ctx.stroke();
    ctx.setLineDash([]);
  }

  // --- scene pieces -----------------------------------------------------------
  function niceStep(x) {
    var d = Math.pow(10, Math.floor(Math.log10(x))), m = x / d;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * d;
  }
  var gridStep = niceStep(ext / 6);
  var margin = 0.18 * ext + 2 * robotH;
  var gx0 = Math.floor((box[0] - margin) / gridStep) * gridStep, gx1 = Math.ceil((box[1] + margin) / gridStep) * gridStep;
  var gy0 = Math.floor((box[2] - margin) / gridStep) * gridStep, gy1 = Math.ceil((box[3] + margin) / gridStep) * gridStep;

  function drawGround(c) {
    for (var x = gx0; x <= gx1 + 1e-9; x += gridStep) { polyline(c, [[x, gy0, 0], [x, gy1, 0]], '#d3dae4', 1); }
    for (var y = gy0; y <= gy1 + 1e-9; y += gridStep) { polyline(c, [[gx0, y, 0], [gx1, y, 0]], '#d3dae4', 1); }
    // Axis arrows at the grid's corner: x red, y green.
    var o = [gx0, gy0, 0];
    polyline(c, [o, [gx0 + gridStep, gy0, 0]], '#c53030', 2.5);
    polyline(c, [o, [gx0, gy0 + gridStep, 0]], '#2f855a', 2.5);
    label(c, [gx0 + 1.15 * gridStep, gy0, 0], 'x', '#c53030');
    label(c, [gx0, gy0 + 1.15 * gridStep, 0], 'y', '#2f855a');
  }

  // Labels placed this frame, so that labels at the same spot (start = goal)
  // are stacked instead of drawn over each other.
  var placed = [];
  function label(c, p, text, color) {
    var pc = toCam(c, p);
    if (pc[2] < c.near) { return; }
    var s = proj(c, pc), y = s[1] - 3;
    for (var i = 0; i < placed.length; i++) {
      if (Math.abs(placed[i][0] - s[0]) < 40 && Math.abs(placed[i][1] - y) < 13) { y = placed[i][1] - 14; i = -1; }
    }
    placed.push([s[0], y]);
    ctx.fillStyle = color; ctx.font = '12px "DejaVu Sans", sans-serif';
    ctx.fillText(text, s[0] + 3, y);
  }

  function groundArrow(c, x, y, th, len, color, width) {
    var tip = [x + len * Math.cos(th), y + len * Math.sin(th), 0];
    var l = [tip[0] + 0.3 * len * Math.cos(th + Math.PI - 0.5), tip[1] + 0.3 * len * Math.sin(th + Math.PI - 0.5), 0];
    var r = [tip[0] + 0.3 * len * Math.cos(th + Math.PI + 0.5), tip[1] + 0.3 * len * Math.sin(th + Math.PI + 0.5), 0];
    polyline(c, [[x, y, 0], tip, l, tip, r], color, width);
  }

  function pathPoints(run, upto) {
    var ts = run.frames.t, qs = run.frames.q, pts = [];
    for (var i = 0; i < ts.length && (upto === undefined || ts[i] <= upto); i++) { pts.push([qs[i][0], qs[i][1], 0]); }
    if (upto !== undefined) { var q = sample(run, upto); if (q) { pts.push([q[0], q[1], 0]); } }
    return pts;
  }

  // Obstacles: a short cylinder per disc (rings at the ground and at the
  // robot's height, four posts), and the robot-radius margin dashed on the ground.
  function drawObstacles(c) {
    (data.obstacles || []).forEach(function (o) {
      var ring = function (r, z) {
        var pts = [];
        for (var i = 0; i <= 48; i++) {
          var a = 2 * Math.PI * i / 48;
          pts.push([o.x + r * Math.cos(a), o.y + r * Math.sin(a), z]);
        }
        return pts;
      };
      var top = 1.1 * robotH;
      polyline(c, ring(o.r, 0), '#4a5568', 2);
      polyline(c, ring(o.r, top), '#4a5568', 2);
      for (var i = 0; i < 4; i++) {
        var a = Math.PI * i / 2;
        var x = o.x + o.r * Math.cos(a), y = o.y + o.r * Math.sin(a);
        polyline(c, [[x, y, 0], [x, y, top]], '#4a5568', 1);
      }
      polyline(c, ring(o.margin, 0), '#a0aec0', 1.5, [6, 4]);
    });
  }

  function drawWaypoints(c) {
    var len = 0.06 * ext + 0.5 * robotH;
    wps.forEach(function (w, i) {
      var color = i === 0 ? '#2f855a' : i === wps.length - 1 ? '#c53030' : '#6b46c1';
      polyline(c, [[w.x, w.y, 0], [w.x, w.y, 1.1 * robotH + 0.02 * ext]], color, 2);
      groundArrow(c, w.x, w.y, w.theta, len, color, 2.5);
      var name = i === 0 ? 'start' : i === wps.length - 1 ? 'goal' : 'wp ' + i;
      label(c, [w.x, w.y, 1.1 * robotH + 0.02 * ext], name + ' (' + w.t.toFixed(1) + ' s)', color);
    });
  }

  // Robot faces: a box body tilted by α about the axle, two wheels (cylinders)
  // at ±dw spinning with φ1 (left) and φ2 (right).
  var LIGHT = norm([0.35, 0.25, 0.9]);
  function shade(rgb, n, alpha) {
    var k = 0.55 + 0.45 * Math.max(0, dot(n, LIGHT));
    return 'rgba(' + Math.round(rgb[0] * k) + ',' + Math.round(rgb[1] * k) + ',' + Math.round(rgb[2] * k) + ',' + alpha + ')';
  }
  function robotFaces(q, bodyRgb, alpha, faces) {
    var th = q[2], al = q[3];
    var fw = [Math.cos(th), Math.sin(th), 0], lf = [-Math.sin(th), Math.cos(th), 0], up = [0, 0, 1];
    var bu = add(mul(up, Math.cos(al)), mul(fw, Math.sin(al)));
    var bf = sub(mul(fw, Math.cos(al)), mul(up, Math.sin(al)));
    var axle = [q[0], q[1], rw];
    // Body box: across ±0.7 dw, depth ±0.55 rw, from 0.3 rw to 2b along the body axis.
    var lo = 0.3 * rw, hi = 2 * bb;
    function corner(sl, sf, su) { return axpy(axle, lf, sl * 0.7 * dw, bf, sf * 0.55 * rw, bu, su ? hi : lo); }
    var quads = [
      [[1, -1, 0], [1, 1, 0], [1, 1, 1], [1, -1, 1], lf],
      [[-1, -1, 0], [-1, -1, 1], [-1, 1, 1], [-1, 1, 0], mul(lf, -1)],
      [[-1, 1, 0], [-1, 1, 1], [1, 1, 1], [1, 1, 0], bf],
      [[-1, -1, 0], [1, -1, 0], [1, -1, 1], [-1, -1, 1], mul(bf, -1)],
      [[-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1], bu],
      [[-1, -1, 0], [-1, 1, 0], [1, 1, 0], [1, -1, 0], mul(bu, -1)]
    ];
    quads.forEach(function (qd) {
      var pts = qd.slice(0, 4).map(function (s) { return corner(s[0], s[1], s[2]); });
      faces.push({ pts: pts, n: qd[4], fill: shade(bodyRgb, qd[4], alpha), stroke: 'rgba(20,30,50,' + (0.6 * alpha) + ')' });
    });
    // Wheels.
    var K = 22, wt = 0.14 * dw;
    [[1, q[4]], [-1, q[5]]].forEach(function (wh) {
      var side = wh[0], phi = wh[1];
      var cw = axpy(axle, lf, side * dw);
      var rim = function (a, s) { return axpy(cw, fw, rw * Math.sin(a), up, rw * Math.cos(a), lf, s * wt); };
      var outer = [], inner = [];
      for (var k = 0; k < K; k++) {
        var a = 2 * Math.PI * k / K;
        outer.push(rim(a, side)); inner.push(rim(a, -side));
        var a2 = 2 * Math.PI * (k + 1) / K, am = 0.5 * (a + a2);
        var nr = add(mul(fw, Math.sin(am)), mul(up, Math.cos(am)));
        faces.push({ pts: [rim(a, 1), rim(a2, 1), rim(a2, -1), rim(a, -1)], n: nr, fill: shade([45, 45, 50], nr, alpha), stroke: null });
      }
      var spokes = [];
      for (var j = 0; j < 3; j++) {
        var sa = phi + 2 * Math.PI * j / 3;
        spokes.push([axpy(cw, lf, side * wt * 1.01), rim(sa, side * 1.01)]);
      }
      var nOut = mul(lf, side);
      faces.push({ pts: outer, n: nOut, fill: shade([95, 100, 110], nOut, alpha), stroke: 'rgba(20,20,20,' + alpha + ')', spokes: spokes, spokeColor: 'rgba(240,200,60,' + alpha + ')' });
      faces.push({ pts: inner.reverse(), n: mul(nOut, -1), fill: shade([95, 100, 110], mul(nOut, -1), alpha), stroke: null });
    });
    return { axle: axle, fw: fw, lf: lf };
  }

  function drawFaces(c, faces) {
    var vis = [];
    faces.forEach(function (f) {
      var centroid = [0, 0, 0];
      f.pts.forEach(function (p) { centroid = add(centroid, p); });
      centroid = mul(centroid, 1 / f.pts.length);
      if (dot(f.n, sub(centroid, c.eye)) >= 0) { return; } // back face
      var pcs = f.pts.map(function (p) { return toCam(c, p); });
      if (pcs.some(function (p) { return p[2] < c.near; })) { return; }
      f.depth = toCam(c, centroid)[2];
      f.pcs = pcs;
      vis.push(f);
    });
    vis.sort(function (a, b) { return b.depth - a.depth; });
    vis.forEach(function (f) {
      ctx.beginPath();
      f.pcs.forEach(function (pc, i) { var s = proj(c, pc); if (i) { ctx.lineTo(s[0], s[1]); } else { ctx.moveTo(s[0], s[1]); } });
      ctx.closePath();
      ctx.fillStyle = f.fill; ctx.fill();
      if (f.stroke) { ctx.strokeStyle = f.stroke; ctx.lineWidth = 1; ctx.stroke(); }
      if (f.spokes) {
        f.spokes.forEach(function (sp) { polyline(c, sp, f.spokeColor, 2); });
      }
    });
  }

  function shadow(c, q, alpha) {
    var pts = [];
    var off = bb * Math.sin(q[3]);
    for (var k = 0; k < 16; k++) {
      var a = 2 * Math.PI * k / 16;
      var fx = off + 1.3 * rw * Math.cos(a), ly = 1.25 * dw * Math.sin(a);
      pts.push([q[0] + fx * Math.cos(q[2]) - ly * Math.sin(q[2]), q[1] + fx * Math.sin(q[2]) + ly * Math.cos(q[2]), 0]);
    }
    var pcs = pts.map(function (p) { return toCam(c, p); });
    if (pcs.some(function (p) { return p[2] < c.near; })) { return; }
    ctx.beginPath();
    pcs.forEach(function (pc, i) { var s = proj(c, pc); if (i) { ctx.lineTo(s[0], s[1]); } else { ctx.moveTo(s[0], s[1]); } });
    ctx.closePath();
    ctx.fillStyle = 'rgba(30,40,60,' + (0.18 * alpha) + ')';
    ctx.fill();
  }

  // --- frame ------------------------------------------------------------------
  var slider = document.getElementById('slider');
  var tlabel = document.getElementById('tlabel');
  var playBtn = document.getElementById('play');
  var camBtn = document.getElementById('camera');
  var speedSel = document.getElementById('speed');
  var ghostSel = document.getElementById('ghost');

  function render() {
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = BG; ctx.fillRect(0, 0, W, H);
    placed = [];
    S.robotBox = null;
    var q = sample(plan, S.time);
    var ghost = S.ghost >= 0 && S.ghost < tracks.length ? tracks[S.ghost] : null;
    var gq = ghost ? sample(ghost, S.time) : null;
    var c = camera(q);
    drawGround(c);
    polyline(c, pathPoints(plan), 'rgba(49,130,206,0.45)', 2);
    if (ghost) { polyline(c, pathPoints(ghost), 'rgba(221,107,32,0.35)', 1.5, [6, 4]); }
    drawObstacles(c);
    drawWaypoints(c);
    polyline(c, pathPoints(plan, S.time), '#1f4e8c', 3);
    if (ghost) { polyline(c, pathPoints(ghost, S.time), '#c05621', 2.5); }
    var faces = [];
    if (q) {
      shadow(c, q, 1);
      groundArrow(c, q[0], q[1], q[2], 3.2 * dw, '#1f4e8c', 2.5);
      robotFaces(q, [66, 133, 214], 1, faces);
      S.robotBox = screenBox(c, faces);
    }
    if (gq) {
      shadow(c, gq, 0.5);
      groundArrow(c, gq[0], gq[1], gq[2], 3.2 * dw, '#c05621', 2);
      robotFaces(gq, [237, 137, 54], 0.5, faces);
    }
    drawFaces(c, faces);
    hud(q, ghost, gq);
    S.frame += 1;
    canvas.setAttribute('data-frame', String(S.frame));
    // Where the plan's robot was drawn, and the HUD's box (CSS px: l,t,r,b).
    canvas.setAttribute('data-robot-box', S.robotBox ? S.robotBox.map(function (v) { return v.toFixed(1); }).join(',') : 'none');
    canvas.setAttribute('data-hud-box', [HUD.l, HUD.t, HUD.r, HUD.b].join(','));
    canvas.setAttribute('data-time', S.time.toFixed(4));
    canvas.setAttribute('data-playing', S.playing ? '1' : '0');
    if (slider) { slider.value = String(Math.round(1000 * (S.time - t0) / (t1 - t0))); }
    if (tlabel) { tlabel.textContent = 't = ' + S.time.toFixed(2) + ' s / ' + t1.toFixed(2) + ' s'; }
  }

  // The screen box (l, t, r, b) of faces' corners; null when one is behind the camera.
  function screenBox(c, faces) {
    var b = [Infinity, Infinity, -Infinity, -Infinity], behind = false;
    faces.forEach(function (f) {
      f.pts.forEach(function (p) {
        var pc = toCam(c, p);
        if (pc[2] < c.near) { behind = true; return; }
        var s = proj(c, pc);
        b = [Math.min(b[0], s[0]), Math.min(b[1], s[1]), Math.max(b[2], s[0]), Math.max(b[3], s[1])];
      });
    });
    return behind || !isFinite(b[0]) ? null : b;
  }

  function hud(q, ghost, gq) {
    ctx.font = '13px "DejaVu Sans", sans-serif';
    ctx.fillStyle = 'rgba(255,255,255,0.82)';
    ctx.fillRect(HUD.l, HUD.t, HUD.r - HUD.l, ghost ? 66 : 48);
    ctx.fillStyle = '#1d2430';
    ctx.fillText('t = ' + S.time.toFixed(2) + ' s   (' + S.speed + '×, ' + (S.mode === 'follow' ? 'follow' : 'orbit') + ')', 16, 26);
    ctx.fillStyle = '#1f4e8c';
    if (q) { ctx.fillText('■ plan    α = ' + q[3].toFixed(3) + ' rad, θ = ' + (q[2] * 180 / Math.PI).toFixed(1) + '°', 16, 45); }
    if (ghost && gq) {
      ctx.fillStyle = '#c05621';
      var name = ghost.label.length > 30 ? ghost.label.slice(0, 29) + '\u2026' : ghost.label;
      ctx.fillText('■ ' + name + '  α = ' + gq[3].toFixed(3) + (ghost.fell ? ' (fell)' : ''), 16, 64);
    }
    ctx.fillStyle = '#4a5568';
    ctx.fillText('robot drawn ×' + sc + ' · grid ' + gridStep + ' m', 16, H - 12);
  }

  // --- playback -----------------------------------------------------------------
  var last = null, pending = false;
  // Next frame on requestAnimationFrame, with a timer as a fallback for
  // contexts that give no animation frames (headless virtual time).
  function schedule() {
    if (pending) { return; }
    pending = true;
    var done = false;
    var run = function () { if (done) { return; } done = true; pending = false; tick(window.performance.now()); };
    window.requestAnimationFrame(run);
    window.setTimeout(run, 40);
  }
  function tick(now) {
    if (!S.playing) { last = null; return; }
    if (last !== null) {
      S.time += Math.min(0.1, Math.max(0, (now - last) / 1000)) * S.speed;
      if (S.time >= t1) { S.time = t1; setPlaying(false); }
    }
    last = now;
    render();
    if (S.playing) { schedule(); }
  }
  function setPlaying(p) {
    S.playing = p;
    if (playBtn) { playBtn.textContent = p ? '❚❚ Pause' : '▶ Play'; }
    canvas.setAttribute('data-playing', p ? '1' : '0');
    if (p) { last = null; schedule(); }
  }
  S.play = function () { if (S.time >= t1) { S.time = t0; } setPlaying(true); };
  S.pause = function () { setPlaying(false); render(); };
  S.seek = function (t) { S.time = Math.min(t1, Math.max(t0, t)); render(); };

  if (playBtn) { playBtn.addEventListener('click', function () { if (S.playing) { S.pause(); } else { S.play(); } }); }
  if (slider) {
    slider.addEventListener('input', function () { S.seek(t0 + (t1 - t0) * Number(slider.value) / 1000); });
  }
  if (speedSel) { speedSel.addEventListener('change', function () { S.speed = Number(speedSel.value) || 1; if (!S.playing) { render(); } }); }
  function setMode(m) {
    S.mode = m; S.zoom = 1;
    if (camBtn) { camBtn.textContent = 'camera: ' + m; }
  }
  if (camBtn) { camBtn.addEventListener('click', function () { setMode(S.mode === 'orbit' ? 'follow' : 'orbit'); render(); }); }
  if (ghostSel) { ghostSel.addEventListener('change', function () { S.ghost = Number(ghostSel.value); render(); }); }

  // Mouse: drag to orbit (yaw, pitch), wheel to zoom.
  var drag = null;
  canvas.addEventListener('pointerdown', function (e) { drag = [e.clientX, e.clientY]; if (canvas.setPointerCapture) { canvas.setPointerCapture(e.pointerId); } });
  canvas.addEventListener('pointerup', function () { drag = null; });
  canvas.addEventListener('pointercancel', function () { drag = null; });
  canvas.addEventListener('pointermove', function (e) {
    if (!drag) { return; }
    var dx = e.clientX - drag[0], dy = e.clientY - drag[1];
    drag = [e.clientX, e.clientY];
    if (S.mode === 'follow') { S.yawOffset -= 0.01 * dx; } else { S.yaw -= 0.01 * dx; }
    S.pitch = Math.min(1.45, Math.max(0.08, S.pitch + 0.01 * dy));
    if (!S.playing) { render(); }
  });
  canvas.addEventListener('wheel', function (e) {
    e.preventDefault();
    S.zoom = Math.min(8, Math.max(0.08, S.zoom * Math.exp(0.0015 * e.deltaY)));
    if (!S.playing) { render(); }
  }, { passive: false });

  // Keys on the focused canvas: space plays/pauses, arrows step 0.1 s, c toggles the camera.
  canvas.setAttribute('tabindex', '0');
  canvas.addEventListener('keydown', function (e) {
    if (e.key === ' ') { if (S.playing) { S.pause(); } else { S.play(); } }
    else if (e.key === 'ArrowRight') { S.seek(S.time + 0.1); }
    else if (e.key === 'ArrowLeft') { S.seek(S.time - 0.1); }
    else if (e.key === 'c') { setMode(S.mode === 'orbit' ? 'follow' : 'orbit'); render(); }
    else { return; }
    e.preventDefault();
  });

  // URL options, then the first frame.
  if (params.get('speed')) { S.speed = Number(params.get('speed')) || 1; if (speedSel) { speedSel.value = String(S.speed); } }
  if (params.get('camera') === 'follow') { setMode('follow'); }
  if (params.get('t')) { S.time = Math.min(t1, Math.max(t0, Number(params.get('t')) || t0)); }
  render();
  // Non-background pixels of the first frame (a self-check the browser test reads).
  try {
    var img = ctx.getImageData(0, 0, canvas.width, canvas.height).data, count = 0;
    for (var i = 0; i < img.length; i += 4) {
      if (Math.abs(img[i] - 0xf4) + Math.abs(img[i + 1] - 0xf7) + Math.abs(img[i + 2] - 0xfb) > 24) { count++; }
    }
    canvas.setAttribute('data-nonbg', String(count));
  } catch (err) { canvas.setAttribute('data-nonbg', 'error: ' + err); }
  if (params.get('autoplay') === '1') { S.play(); }
  if (params.get('selftest') === '1') { selftest(); }

  // ?selftest=1: drive the controls as a user would and record the outcome in
  // data-selftest on the canvas ("pass" or the list of failures).
  function selftest() {
    var fails = [];
    function check(ok, what) { if (!ok) { fails.push(what); } }
    function fire(el, type) { el.dispatchEvent(new Event(type, { bubbles: true })); }
    S.pause(); S.seek(t0);
    playBtn.click();
    check(S.playing, 'play button did not start playing');
    var tStart = S.time, fStart = S.frame;
    window.setTimeout(function () {
      check(S.time > tStart, 'time did not advance while playing');
      check(S.frame > fStart, 'no frames drawn while playing');
      playBtn.click();
      check(!S.playing, 'pause button did not stop');
      var tPaused = S.time;
      window.setTimeout(function () {
        check(S.time === tPaused, 'time moved while paused');
        slider.value = '500'; fire(slider, 'input');
        check(Math.abs(S.time - (t0 + 0.5 * (t1 - t0))) < 1e-6 * (t1 - t0) + 1e-9, 'slider did not seek');
        speedSel.value = '4'; fire(speedSel, 'change');
        check(S.speed === 4, 'speed select did not set 4x');
        camBtn.click();
        check(S.mode === 'follow', 'camera button did not switch to follow');
        camBtn.click();
        check(S.mode === 'orbit', 'camera button did not switch back to orbit');
        var yaw = S.yaw, pitch = S.pitch;
        canvas.dispatchEvent(new PointerEvent('pointerdown', { clientX: 100, clientY: 100, pointerId: 1, bubbles: true }));
        canvas.dispatchEvent(new PointerEvent('pointermove', { clientX: 160, clientY: 80, pointerId: 1, bubbles: true }));
        canvas.dispatchEvent(new PointerEvent('pointerup', { clientX: 160, clientY: 80, pointerId: 1, bubbles: true }));
        check(S.yaw !== yaw && S.pitch !== pitch, 'dragging did not orbit the camera');
        var zoom = S.zoom;
        canvas.dispatchEvent(new WheelEvent('wheel', { deltaY: 200, bubbles: true, cancelable: true }));
        check(S.zoom > zoom, 'wheel did not zoom');
        S.seek(t0);
        canvas.dispatchEvent(new KeyboardEvent('keydown', { key: 'ArrowRight', bubbles: true }));
        check(Math.abs(S.time - Math.min(t1, t0 + 0.1)) < 1e-9, 'arrow key did not step the time');
        if (ghostSel) {
          ghostSel.value = '-1'; fire(ghostSel, 'change');
          check(S.ghost === -1, 'ghost select did not hide the ghost');
          ghostSel.value = '0'; fire(ghostSel, 'change');
        }
        canvas.setAttribute('data-selftest', fails.length ? 'fail: ' + fails.join('; ') : 'pass');
      }, 300);
    }, 600);
  }
})();

// wip-report: the interactive time charts, drawn with uPlot (assets/vendor/).
// Each .figure.chart holds its data as JSON (written by src/chart.rs).
// Drag across a chart to zoom every chart to that time window, double-click
// to reset; the run toggles (#run-toggles) and the legends show or hide a run
// in every chart. URL options: ?window=T0,T1 (seconds), ?runs=0,3 (the runs
// shown, 0-based), ?charttest=1 (a self-test that drives a zoom and a toggle
// and records the outcome in data-chart-selftest on <body>).
// State for tests and the console: window.__wipCharts.
(function () {
  'use strict';
  if (typeof uPlot === 'undefined') { return; }
  var figs = document.querySelectorAll('.figure.chart');
  var charts = [];
  var shown = {}; // run index -> false when hidden
  var syncing = false;
  var W = 600, H = 300;

  function runShown(run) { return run === null || run === undefined || shown[run] !== false; }

  // The y range of the shown series in the shown time window: those that set
  // the axis (in_range), else every shown one; padded by 4 %.
  function yRange(u, spec) {
    var xs = u.data[0], x0 = u.scales.x.min, x1 = u.scales.x.max;
    function over(ranged) {
      var lo = Infinity, hi = -Infinity;
      for (var i = 1; i < u.series.length; i++) {
        var s = spec.series[i - 1];
        if (!u.series[i].show || (ranged && !s.in_range)) { continue; }
        var ys = u.data[i];
        for (var k = 0; k < xs.length; k++) {
          var v = ys[k];
          if (v === null || xs[k] < x0 || xs[k] > x1) { continue; }
          if (v < lo) { lo = v; }
          if (v > hi) { hi = v; }
        }
      }
      return [lo, hi];
    }
    var r = over(true);
    if (!(r[0] <= r[1])) { r = over(false); }
    if (!(r[0] <= r[1])) { return [0, 1]; }
    var span = r[1] - r[0];
    var pad = span > 1e-300 ? 0.04 * span : (r[0] === 0 ? 1 : 0.1 * Math.abs(r[0]));
    return [r[0] - pad, r[1] + pad];
  }

  // Falls: a cross in the run's colour, its y held inside the axis.
  function drawMarks(u, spec) {
    var ctx = u.ctx, lo = u.scales.y.min, hi = u.scales.y.max;
    ctx.save();
    ctx.lineWidth = 3 * uPlot.pxRatio;
    spec.marks.forEach(function (m) {
      if (m.x < u.scales.x.min || m.x > u.scales.x.max) { return; }
      var x = u.valToPos(m.x, 'x', true), y = u.valToPos(Math.min(hi, Math.max(lo, m.y)), 'y', true);
      var d = 6 * uPlot.pxRatio;
      ctx.strokeStyle = m.color;
      ctx.beginPath();
      ctx.moveTo(x - d, y - d); ctx.lineTo(x + d, y + d);
      ctx.moveTo(x - d, y + d); ctx.lineTo(x + d, y - d);
      ctx.stroke();
    });
    ctx.restore();
  }

  function setWindow(x0, x1) {
    charts.forEach(function (c) { c.u.setScale('x', { min: x0, max: x1 }); });
  }
  // The whole time of every chart.
  function fullWindow() {
    var lo = Infinity, hi = -Infinity;
    charts.forEach(function (c) {
      var xs = c.u.data[0];
      if (xs.length) { lo = Math.min(lo, xs[0]); hi = Math.max(hi, xs[xs.length - 1]); }
    });
    return lo < hi ? [lo, hi] : null;
  }
  function resetWindow() {
    var w = fullWindow();
    if (w) { setWindow(w[0], w[1]); }
  }

  function setRun(run, on) {
    shown[run] = on;
    syncing = true;
    charts.forEach(function (c) {
      c.spec.series.forEach(function (s, i) {
        if (s.run === run && c.u.series[i + 1].show !== on) { c.u.setSeries(i + 1, { show: on }); }
      });
    });
    syncing = false;
    var box = document.querySelector('#run-toggles input[data-run="' + run + '"]');
    if (box) { box.checked = on; }
  }

  function record(fig, u, spec) {
    fig.setAttribute('data-xmin', String(u.scales.x.min));
    fig.setAttribute('data-xmax', String(u.scales.x.max));
    var colors = {};
    spec.series.forEach(function (s, i) { if (s.kind === 'line' && u.series[i + 1].show) { colors[s.color] = 1; } });
    fig.setAttribute('data-colors', String(Object.keys(colors).length));
  }

  // Text checks for the layout test: legend or title text over the plotting
  // area, or outside the card.
  function checkText(fig, u) {
    var over = u.over.getBoundingClientRect(), card = fig.getBoundingClientRect();
    var overlaps = 0, outside = 0;
    var texts = fig.querySelectorAll('.u-label, .u-title');
    for (var i = 0; i < texts.length; i++) {
      var b = texts[i].getBoundingClientRect();
      if (b.width === 0 || b.height === 0) { continue; }
      if (b.left < over.right && b.right > over.left && b.top < over.bottom && b.bottom > over.top) { overlaps++; }
      if (b.left < card.left - 0.5 || b.right > card.right + 0.5 || b.top < card.top - 0.5 || b.bottom > card.bottom + 0.5) { outside++; }
    }
    fig.setAttribute('data-text-overlaps', String(overlaps));
    fig.setAttribute('data-text-outside', String(outside));
  }

  Array.prototype.forEach.call(figs, function (fig) {
    var spec = JSON.parse(fig.querySelector('.chart-data').textContent);
    var host = fig.querySelector('.chart-host');
    var data = [spec.x].concat(spec.series.map(function (s) { return s.y; }));
    var opts = {
      title: spec.title,
      width: W, height: H,
      legend: { live: false },
      cursor: {
        sync: { key: 'wip-time' },
        drag: { x: true, y: false },
        // Double-click resets every chart to the whole time of all of them.
        bind: { dblclick: function () { return function () { resetWindow(); return null; }; } }
      },
      scales: { x: { time: false }, y: { auto: true, range: function (u) { return yRange(u, spec); } } },
      axes: [
        { label: spec.x_label, stroke: '#333', grid: { stroke: '#ebebeb' } },
        { label: spec.y_label, stroke: '#333', size: 64, grid: { stroke: '#ebebeb' } }
      ],
      series: [{ label: spec.x_label }].concat(spec.series.map(function (s) {
        var points = s.kind === 'points';
        return {
          label: s.label,
          stroke: s.color,
          width: s.kind === 'bound' ? 1 : s.width,
          dash: s.dash ? (s.kind === 'bound' ? [6, 4] : [7, 4]) : undefined,
          paths: points ? function () { return null; } : undefined,
          points: points ? { show: true, size: 7, fill: s.color, stroke: s.color } : { show: false },
          spanGaps: false,
          show: runShown(s.run)
        };
      })),
      hooks: {
        ready: [function (u) { record(fig, u, spec); checkText(fig, u); }],
        draw: [function (u) { drawMarks(u, spec); }],
        setScale: [function (u, key) {
          if (key !== 'x') { return; }
          record(fig, u, spec);
          if (syncing) { return; }
          syncing = true;
          charts.forEach(function (c) { if (c.u !== u) { c.u.setScale('x', { min: u.scales.x.min, max: u.scales.x.max }); } });
          syncing = false;
        }],
        setSeries: [function (u, i, o) {
          record(fig, u, spec);
          if (syncing || i === null || !o || o.show === undefined) { return; }
          var s = spec.series[i - 1];
          if (s && s.run !== null && s.run !== undefined) { setRun(s.run, o.show); }
        }]
      }
    };
    var u = new uPlot(opts, data, host);
    charts.push({ fig: fig, u: u, spec: spec });
  });

  resetWindow();
  var panel = document.getElementById('run-toggles');
  if (panel) {
    panel.addEventListener('change', function (e) {
      var run = e.target.getAttribute('data-run');
      if (run !== null) { setRun(Number(run), e.target.checked); }
    });
    panel.addEventListener('click', function (e) {
      var all = e.target.getAttribute('data-all');
      if (all !== null) {
        panel.querySelectorAll('input[data-run]').forEach(function (b) { setRun(Number(b.getAttribute('data-run')), all === '1'); });
      } else if (e.target.getAttribute('data-reset') !== null) { resetWindow(); }
    });
  }

  var params = new URLSearchParams(window.location.search);
  if (params.get('runs') !== null && panel) {
    var keep = {};
    params.get('runs').split(',').forEach(function (r) { if (r !== '') { keep[Number(r)] = 1; } });
    panel.querySelectorAll('input[data-run]').forEach(function (b) {
      var r = Number(b.getAttribute('data-run'));
      setRun(r, !!keep[r]);
    });
  }
  if (params.get('window')) {
    var w = params.get('window').split(',').map(Number);
    if (w.length === 2 && w[0] < w[1]) { setWindow(w[0], w[1]); }
  }
  window.__wipCharts = { charts: charts, setWindow: setWindow, resetWindow: resetWindow, setRun: setRun, shown: shown };
  // After uPlot's first drawing (it draws in a microtask after construction).
  if (params.get('charttest') === '1') { window.setTimeout(selftest, 50); }

  // Pixels of `color` (#rrggbb) in a chart's canvas, and a checksum of all of them.
  function ink(c, color) {
    var cv = c.u.ctx.canvas, img = c.u.ctx.getImageData(0, 0, cv.width, cv.height).data;
    var r = parseInt(color.slice(1, 3), 16), g = parseInt(color.slice(3, 5), 16), b = parseInt(color.slice(5, 7), 16);
    var count = 0, sum = 0;
    for (var i = 0; i < img.length; i += 4) {
      if (Math.abs(img[i] - r) + Math.abs(img[i + 1] - g) + Math.abs(img[i + 2] - b) < 30) { count++; }
      sum = (sum * 31 + img[i] + 7 * img[i + 1] + 13 * img[i + 2]) % 1000000007;
    }
    return { count: count, sum: sum };
  }

  // Drive a zoom (a drag over a chart) and a run toggle (its checkbox) as a
  // user would; each must change what every chart draws. uPlot redraws in a
  // microtask, so each look at the pixels waits for the next timer.
  function selftest() {
    var fails = [];
    function check(ok, what) { if (!ok) { fails.push(what); } }
    function done() { document.body.setAttribute('data-chart-selftest', fails.length ? 'fail: ' + fails.join('; ') : 'pass'); }
    var c = charts.filter(function (c) { return c.spec.series.some(function (s) { return s.run === 0; }); })[0];
    if (!c) { fails.push('no chart of run #1'); done(); return; }
    var color = c.spec.series.filter(function (s) { return s.run === 0; })[0].color;
    var before = ink(c, color);
    var full = [c.u.scales.x.min, c.u.scales.x.max];
    // uPlot caches the plot's position (at its creation, before the page's layout settled).
    c.u.syncRect();
    var rect = c.u.over.getBoundingClientRect();
    function mouse(type, fx, target) {
      (target || c.u.over).dispatchEvent(new MouseEvent(type, {
        clientX: rect.left + fx * rect.width, clientY: rect.top + 0.5 * rect.height,
        button: 0, buttons: 1, movementX: 5, movementY: 0, bubbles: true, cancelable: true, view: window
      }));
    }
    mouse('mousemove', 0.20); mouse('mousedown', 0.20); mouse('mousemove', 0.25); mouse('mousemove', 0.30);
    mouse('mouseup', 0.30, document);
    window.setTimeout(function () {
      var zoomed = [c.u.scales.x.min, c.u.scales.x.max];
      check(zoomed[0] > full[0] && zoomed[1] < full[1], 'dragging did not zoom: ' + full + ' -> ' + zoomed);
      charts.forEach(function (o) {
        check(Math.abs(o.u.scales.x.min - zoomed[0]) < 1e-9 && Math.abs(o.u.scales.x.max - zoomed[1]) < 1e-9, o.fig.id + ' did not follow the zoom');
      });
      var afterZoom = ink(c, color);
      check(afterZoom.sum !== before.sum, 'the zoom did not change what is drawn');
      var box = document.querySelector('#run-toggles input[data-run="0"]');
      check(!!box, 'no toggle of run #1');
      if (!box) { done(); return; }
      box.click();
      window.setTimeout(function () {
        charts.forEach(function (o) {
          o.spec.series.forEach(function (s, i) { if (s.run === 0) { check(!o.u.series[i + 1].show, o.fig.id + ' still shows run #1'); } });
        });
        var hidden = ink(c, color);
        check(hidden.count < afterZoom.count, 'hiding run #1 did not remove its colour: ' + afterZoom.count + ' -> ' + hidden.count);
        box.click();
        check(c.u.series.some(function (s, i) { return i > 0 && c.spec.series[i - 1].run === 0 && s.show; }), 'showing run #1 again failed');
        c.u.over.dispatchEvent(new MouseEvent('dblclick', { bubbles: true, cancelable: true, view: window }));
        window.setTimeout(function () {
          check(Math.abs(c.u.scales.x.min - full[0]) < 1e-9 && Math.abs(c.u.scales.x.max - full[1]) < 1e-9,
            'double-click did not reset the zoom: ' + [c.u.scales.x.min, c.u.scales.x.max]);
          done();
        }, 30);
      }, 30);
    }, 30);
  }
})();

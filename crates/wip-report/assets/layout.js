// wip-report: record where the figures and the canvas are on the page, in
// CSS pixels of the document, as data-rect="x,y,w,h" (read by the browser test
// to find the regions of a screenshot), and count the SVG elements drawn.
(function () {
  'use strict';
  function record() {
    var els = document.querySelectorAll('.figure, #anim');
    for (var i = 0; i < els.length; i++) {
      var r = els[i].getBoundingClientRect();
      els[i].setAttribute('data-rect', [
        Math.round(r.left + window.scrollX), Math.round(r.top + window.scrollY),
        Math.round(r.width), Math.round(r.height)
      ].join(','));
      var svg = els[i].querySelector('svg');
      if (svg) { els[i].setAttribute('data-svg-elements', String(svg.querySelectorAll('*').length)); }
    }
    document.body.setAttribute('data-layout', 'done');
  }
  if (document.readyState === 'loading') {
    document.addEventListener('DOMContentLoaded', record);
  } else {
    record();
  }
  window.addEventListener('resize', record);
})();

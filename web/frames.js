// Holds the page's animation frames to one per interval while the Web Workers compute (the app
// calls window.stewartHoldFrames(ms), 0 to let them go): any input lets the next frame through at
// once, so the page stays responsive. A frame then moves only the progress bar, egui asks for two
// after each change, and a software renderer spends hundreds of milliseconds of a core on each.
(function () {
  var request = window.requestAnimationFrame.bind(window);
  var cancel = window.cancelAnimationFrame.bind(window);
  var interval = 0;
  var last = -Infinity;
  var input = false;
  // The id handed out for a frame -> the browser's id of its latest request.
  var live = new Map();
  window.requestAnimationFrame = function (callback) {
    var id;
    var step = function (t) {
      if (interval > 0 && !input && performance.now() - last < interval) {
        live.set(id, request(step));
        return;
      }
      live.delete(id);
      input = false;
      last = performance.now();
      callback(t);
    };
    id = request(step);
    live.set(id, id);
    return id;
  };
  window.cancelAnimationFrame = function (id) {
    if (live.has(id)) {
      cancel(live.get(id));
      live.delete(id);
    } else {
      cancel(id);
    }
  };
  ["pointerdown", "pointermove", "pointerup", "wheel", "keydown", "keyup", "touchstart", "touchmove", "touchend", "resize"]
    .forEach(function (name) {
      window.addEventListener(name, function () { input = true; }, true);
    });
  window.stewartHoldFrames = function (ms) {
    interval = ms > 0 ? ms : 0;
  };
})();

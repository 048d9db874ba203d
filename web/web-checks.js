// Says clearly when the browser lacks WebAssembly or WebGL, and registers the offline service worker.
(function () {
  var text = document.getElementById("loading_text");
  function fail(message) {
    if (text) { text.textContent = message; }
  }
  if (typeof WebAssembly !== "object") {
    fail("Stewart Dock needs WebAssembly, which this browser does not provide.");
    return;
  }
  var probe = document.createElement("canvas");
  var gl = probe.getContext("webgl2") || probe.getContext("webgl");
  if (!gl && !navigator.gpu) {
    fail("Stewart Dock needs WebGL or WebGPU, which this browser does not provide (or has turned off).");
    return;
  }
  if ("serviceWorker" in navigator && location.protocol !== "file:") {
    // The app's files have hashed names the worker cannot know in advance: once it runs, hand it
    // every same-origin file this page loaded, so the next visit also works offline.
    navigator.serviceWorker.register("sw.js").then(function () {
      return navigator.serviceWorker.ready;
    }).then(function (registration) {
      function send() {
        var urls = performance.getEntriesByType("resource").map(function (e) { return e.name; })
          .filter(function (u) { return u.indexOf(location.origin) === 0; });
        urls.push(location.href.split("#")[0]);
        if (registration.active) { registration.active.postMessage({ cache: urls }); }
      }
      var later = function () { setTimeout(send, 2000); setTimeout(send, 10000); };
      if (document.readyState === "complete") { later(); } else { window.addEventListener("load", later); }
    }).catch(function () { /* offline use is optional */ });
  }
})();

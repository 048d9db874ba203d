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
    navigator.serviceWorker.register("sw.js").catch(function () { /* offline use is optional */ });
  }
})();

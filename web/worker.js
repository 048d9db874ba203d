// A Web Worker for Stewart Dock's docking maps and dispersions: it loads the app's own wasm (the
// module the page compiled, sent in the first message) and answers each piece's request (JSON
// text) with its reply. It shares nothing with the page but messages.
let answer = null;
self.onmessage = async (event) => {
  const data = event.data;
  if (data && data.init) {
    try {
      const loader = await import(data.loader);
      await loader.default({ module_or_path: data.module });
      answer = loader.worker_answer;
      self.postMessage({ ready: true });
    } catch (e) {
      self.postMessage({ failed: "it could not load the app: " + e });
    }
    return;
  }
  if (answer === null) {
    self.postMessage({ failed: "it was sent a piece before it had loaded" });
    return;
  }
  try {
    const start = performance.now();
    const reply = answer(data);
    self.postMessage({ reply, ms: performance.now() - start });
  } catch (e) {
    // A panic leaves this instance unusable: say so once and take no more pieces.
    answer = null;
    self.postMessage({ failed: "it stopped: " + e });
  }
};

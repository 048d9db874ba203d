// Offline support: cache the app's files on first visit, serve from the cache when offline.
const CACHE = "stewart-dock-v3";
self.addEventListener("install", (event) => {
  event.waitUntil(caches.open(CACHE).then((c) => c.addAll(["./", "./index.html", "./manifest.json", "./favicon.svg", "./worker.js"])));
  self.skipWaiting();
});
self.addEventListener("activate", (event) => {
  event.waitUntil(
    caches.keys().then((keys) => Promise.all(keys.filter((k) => k !== CACHE).map((k) => caches.delete(k))))
  );
  self.clients.claim();
});
// The page sends the files it loaded (the wasm and its loader have hashed names): cache them.
self.addEventListener("message", (event) => {
  const urls = ((event.data && event.data.cache) || []).filter((u) => {
    try { return new URL(u).origin === self.location.origin; } catch (e) { return false; }
  });
  event.waitUntil(
    caches.open(CACHE).then((c) => Promise.all(urls.map((u) => fetch(u).then((r) => (r.ok ? c.put(u, r) : null)).catch(() => null))))
  );
});
self.addEventListener("fetch", (event) => {
  const request = event.request;
  if (request.method !== "GET" || new URL(request.url).origin !== self.location.origin) {
    return;
  }
  // Network first (so a new build is picked up), falling back to the cache when offline.
  event.respondWith(
    fetch(request)
      .then((response) => {
        const copy = response.clone();
        caches.open(CACHE).then((c) => c.put(request, copy));
        return response;
      })
      .catch(() => caches.match(request, { ignoreSearch: true }))
  );
});

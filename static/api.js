/* The REST client: cached GETs, and writes with the link's token and this tab's owner secret. */
export const cache = new Map();

function apiUrl(path, params = {}) {
  const q = new URLSearchParams();
  for (const k of Object.keys(params).sort()) q.set(k, String(params[k]));
  const s = q.toString();
  return s ? `${path}?${s}` : path;
}

/** GET a JSON document once; concurrent and later calls share the same promise. */
export function getJSON(path, params, { fresh = false } = {}) {
  const url = apiUrl(path, params);
  if (!fresh && cache.has(url)) return cache.get(url);
  const p = fetch(url, { headers: { Accept: "application/json" } }).then(async (r) => {
    if (!r.ok) throw new Error(`${r.status} ${url}`);
    return r.json();
  });
  cache.set(url, p);
  p.catch(() => cache.delete(url));
  return p;
}

/* A server reachable beyond loopback wants a token for writes; a link may carry it as #token=... */
export const TOKEN = new URLSearchParams(location.hash.slice(1)).get("token");

/* The owner secret the first POST /api/solves returned: later POSTs send it, so every job this page
 * queues is one owner's, which its cancel buttons (DELETE) must show. Kept for the tab's life. */
let ownerSecret = sessionStorage.getItem("bsb-owner-secret");

/** POST (or another write) with the token and owner secret when there are; throws with the API's
 * detail on failure. */
export async function postJSON(path, body, method = "POST") {
  const headers = { "Content-Type": "application/json" };
  if (TOKEN) headers.Authorization = `Bearer ${TOKEN}`;
  if (ownerSecret) headers["X-Owner-Secret"] = ownerSecret;
  const r = await fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const data = await r.json().catch(() => ({}));
  if (!r.ok) throw new Error(`${r.status} ${path}: ${JSON.stringify(data.detail ?? data)}`);
  if (data.owner_secret && data.owner_secret !== ownerSecret) {
    ownerSecret = data.owner_secret;
    sessionStorage.setItem("bsb-owner-secret", ownerSecret);
  }
  return data;
}

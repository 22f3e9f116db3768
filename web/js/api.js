// The REST API of `appell serve` (README.md: the request/response contract).
import { energyFromCbor } from './series.js';

const BASE = '/api/v1';

// `?encoding=json` in the page's address (e.g. /?encoding=json#request=…) makes the page ask
// POST /energy for JSON only, never CBOR: for comparing the two (scripts/bench_browser.mjs).
// Without it (the default) the page asks for CBOR, JSON its fallback.
const JSON_ONLY = new URLSearchParams(globalThis.location?.search ?? '').get('encoding') === 'json';

export class ApiError extends Error {
  constructor(status, body) {
    const e = body?.error ?? {};
    super(e.message ?? `HTTP ${status}`);
    this.status = status;
    this.code = e.code ?? 'http_error';
    this.field = e.field ?? '';
    // an optimization that met no limit (422 infeasible_limits) reports its search
    this.optimization = e.optimization ?? null;
  }
}

async function send(path, options) {
  try {
    return await fetch(BASE + path, options);
  } catch (err) {
    throw new ApiError(0, { error: { code: 'network', message: `cannot reach the server (${err.message})` } });
  }
}

async function call(path, options = {}) {
  const res = await send(path, options);
  return read(res);
}

// A response's body is read as a Blob first: Chromium then drains the network's pipe in its
// browser process, which for megabytes takes half the time of res.arrayBuffer() or res.json()
// (headless, 2 cores: the 10,001-sample answer, 7.1 MB of CBOR, 80 ms instead of 155; 13.4 MB
// of JSON, 400 ms instead of 715 with the parse).
const jsonOf = async (res) => JSON.parse(await (await res.blob()).text());

async function read(res) {
  const type = res.headers.get('content-type') ?? '';
  const body = type.includes('json') ? await jsonOf(res).catch(() => null) : await res.blob();
  if (!res.ok) throw new ApiError(res.status, type.includes('json') ? body : null);
  return body;
}

// POST /energy asks for CBOR (series as float64 typed arrays, see series.js) and takes JSON
// too: errors are JSON documents, and a server that has no CBOR answers JSON. An answer that
// does not decode is asked for again as JSON.
async function energy(request) {
  const body = JSON.stringify(request);
  const post = (accept) => ({ method: 'POST', headers: { 'Content-Type': 'application/json', Accept: accept }, body });
  if (JSON_ONLY) return call('/energy', post('application/json'));
  const res = await send('/energy', post('application/cbor, application/json;q=0.9'));
  if (!(res.headers.get('content-type') ?? '').includes('cbor')) return read(res);
  let doc = null;
  try {
    doc = energyFromCbor(await (await res.blob()).arrayBuffer());
  } catch (err) {
    console.warn(`the CBOR answer of /energy does not decode (${err.message}): asking for JSON`);
  }
  if (!res.ok) throw new ApiError(res.status, doc);
  if (doc?.error) throw new ApiError(res.status, doc);
  return doc ?? call('/energy', post('application/json'));
}

export const api = {
  models: () => call('/models'),
  model: (id) => call(`/models/${encodeURIComponent(id)}`),
  presets: () => call('/presets'),
  openapi: () => call('/openapi.json'),
  energy,
  describe: (request) =>
    call('/describe', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(request) }),
  render: (request) =>
    call('/render', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(request) }),
};

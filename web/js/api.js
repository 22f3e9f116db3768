// The REST API of `appell serve` (README.md: the request/response contract).
const BASE = '/api/v1';

export class ApiError extends Error {
  constructor(status, body) {
    const e = body?.error ?? {};
    super(e.message ?? `HTTP ${status}`);
    this.status = status;
    this.code = e.code ?? 'http_error';
    this.field = e.field ?? '';
  }
}

async function call(path, options = {}) {
  let res;
  try {
    res = await fetch(BASE + path, options);
  } catch (err) {
    throw new ApiError(0, { error: { code: 'network', message: `cannot reach the server (${err.message})` } });
  }
  const type = res.headers.get('content-type') ?? '';
  const body = type.includes('json') ? await res.json().catch(() => null) : await res.blob();
  if (!res.ok) throw new ApiError(res.status, type.includes('json') ? body : null);
  return body;
}

export const api = {
  models: () => call('/models'),
  model: (id) => call(`/models/${encodeURIComponent(id)}`),
  presets: () => call('/presets'),
  openapi: () => call('/openapi.json'),
  energy: (request) =>
    call('/energy', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(request) }),
  describe: (request) =>
    call('/describe', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(request) }),
  render: (request) =>
    call('/render', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(request) }),
};

// Exports (CSV, JSON, PNG through the server's renderer) and the URL fragment that holds the
// request: #request=<base64url of the JSON>.

export function encodeRequest(request) {
  const bytes = new TextEncoder().encode(JSON.stringify(request));
  let bin = '';
  for (let i = 0; i < bytes.length; i += 0x8000) bin += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(bin).replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
}

export function decodeRequest(text) {
  const b64 = text.replace(/-/g, '+').replace(/_/g, '/');
  const bin = atob(b64 + '='.repeat((4 - (b64.length % 4)) % 4));
  const bytes = Uint8Array.from(bin, (c) => c.charCodeAt(0));
  return JSON.parse(new TextDecoder().decode(bytes));
}

// The request a link's #request=… holds (an object), else null: none there, or one that does
// not decode to an object (hasRequestInHash tells the two apart).
export function requestFromHash(hash) {
  const r = new URLSearchParams(String(hash ?? '').replace(/^#/, '')).get('request');
  if (!r) return null;
  try {
    const request = decodeRequest(r);
    return request && typeof request === 'object' && !Array.isArray(request) ? request : null;
  } catch {
    return null;
  }
}

export const hasRequestInHash = (hash) => new URLSearchParams(String(hash ?? '').replace(/^#/, '')).has('request');

// RFC 7386 merge patch, as the server applies a request's keys to its preset's.
export function mergePatch(target, patch) {
  if (!patch || typeof patch !== 'object' || Array.isArray(patch)) return structuredClone(patch);
  const out = target && typeof target === 'object' && !Array.isArray(target) ? { ...target } : {};
  for (const [key, value] of Object.entries(patch)) {
    if (key === '__proto__') continue; // no request key: it would set the object's prototype
    if (value === null) delete out[key];
    else out[key] = mergePatch(out[key], value);
  }
  return out;
}

export function hashForRequest(request) {
  return `#request=${encodeRequest(request)}`;
}

export function download(name, blob) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

// (a series from CBOR holds NaN where JSON has null: both an empty cell)
const csvCell = (v) => (v == null || (typeof v === 'number' && !Number.isFinite(v)) ? '' : typeof v === 'number' ? String(v) : `"${String(v).replace(/"/g, '""')}"`);

// One row per sample: time, q and derivatives per joint, energies, the highest-derivative
// parts, forces and their rates per joint, the accelerometer reading; units in the header.
export function resultToCsv(result) {
  const cols = [];
  const u = result.units ?? {};
  cols.push({ name: `time [${u.time ?? 's'}]`, get: (i) => result.time[i] });
  const joints = result.joints ?? [];
  const types = result.joint_types ?? [];
  const der = [['q', 0], ['qd', 1], ['qdd', 2], ['qddd', 3], ['qdddd', 4]];
  for (const [key, k] of der) {
    if (!result[key]) continue;
    joints.forEach((name, j) => {
      const base = types[j] === 'prismatic' ? 'm' : 'rad';
      cols.push({ name: `${key}_${name} [${base}${k ? `/s^${k}` : ''}]`, get: (i) => result[key][i][j] });
    });
  }
  for (const p of Object.keys(result.energy ?? {}).sort()) cols.push({ name: `E${p} [${u.energy?.[p] ?? ''}]`, get: (i) => result.energy[p][i] });
  for (const p of Object.keys(result.energy_highest ?? {}).sort()) cols.push({ name: `E${p}_highest [${u.energy?.[p] ?? ''}]`, get: (i) => result.energy_highest[p][i] });
  for (const p of Object.keys(result.energy_by_link ?? {}).sort())
    (result.links ?? []).forEach((link, j) => cols.push({ name: `E${p}_${link} [${u.energy_by_link?.[p] ?? ''}]`, get: (i) => result.energy_by_link[p][i][j] }));
  const forceName = { 0: 'Q', 1: 'dQ', 2: 'ddQ' };
  for (const k of Object.keys(result.generalized_force ?? {}).sort())
    joints.forEach((name, j) => cols.push({ name: `${forceName[k] ?? 'Q' + k}_${name} [${u.generalized_force?.[k] ?? ''}]`, get: (i) => result.generalized_force[k][i][j] }));
  if (result.sensor?.reading) cols.push({ name: `sensor_${result.sensor.link} [${result.sensor.unit ?? 'm/s^2'}]`, get: (i) => result.sensor.reading[i] });
  const lines = [cols.map((c) => csvCell(c.name)).join(',')];
  for (let i = 0; i < result.time.length; i++) lines.push(cols.map((c) => csvCell(c.get(i))).join(','));
  return lines.join('\n') + '\n';
}

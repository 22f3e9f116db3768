// The energy response's series, from either of its encodings (README.md: the API):
//
// - JSON: nested arrays, time[sample], q[sample][joint], energy["p"][sample], …
// - CBOR (Accept: application/cbor): the same document, but every series is ONE RFC 8746
//   typed array (tag 86, float64 little endian; cbor-x decodes it to a Float64Array) of its
//   numbers sample by sample: q is [sample][joint] flattened, mass_matrix [sample][row][col].
//
// The page reads both the same way, result.q[i][j] and result.energy[p][i]: a CBOR series of
// one number per sample stays its Float64Array, the others become an Array of per-sample
// Float64Array.subarray views into the one decoded buffer (no copy), built on first read (at
// 10,001 samples the views are ~200,000 objects, which the plots never need); column() reads
// a joint's (or link's) column strided from the buffer without building them.
// plainDocument() gives back the JSON document.
import { decode, addExtension } from 'cbor-x';
import { whole } from './decimate.js';

const ENCODING = Symbol('encoding');
// owner (the document, or one of its objects keyed by order) → { key: { flat, stride } } of
// its [sample][…] CBOR series
const FLATS = new WeakMap();

// A float64 typed array (tag 86) is a Float64Array view of the answer's buffer, not a copy:
// the server writes each one's bytes at a multiple of 8 in the answer (units.encoding says so),
// where a view can start. One that is not (another server's) is copied. (Little-endian
// machines, as every browser's: else cbor-x's own decoding.)
const LITTLE_ENDIAN = new Uint8Array(new Uint16Array([1]).buffer)[0] === 1;
if (LITTLE_ENDIAN)
  addExtension({
    tag: 86,
    decode(bytes) {
      if (bytes.byteOffset % 8 === 0) return new Float64Array(bytes.buffer, bytes.byteOffset, bytes.length / 8);
      return new Float64Array(bytes.slice().buffer);
    },
  });

// Series holding one value per sample, or [sample][…]; keyed by order ("0", "1", …) for those
// in ORDERED.
const TOP = ['time', 'q', 'qd', 'qdd', 'qddd', 'qdddd', 'q5', 'q6', 'q7', 'mass_matrix'];
const ORDERED = ['energy', 'energy_highest', 'energy_by_link', 'energy_gradient', 'generalized_force', 'equation_terms'];
const ONE_PER_SAMPLE = new Set(['time', 'energy', 'energy_highest']);

function rowsOf(flat, samples, width) {
  const rows = new Array(samples);
  for (let i = 0; i < samples; i++) rows[i] = flat.subarray(i * width, (i + 1) * width);
  return rows;
}

// Shapes owner[key], the flat CBOR series `name` (energy["2"]: owner energy, key "2") of
// `samples` samples: the Float64Array itself for one value a sample, else its per-sample
// views, built on first read (mass_matrix: each sample's rows too).
function shape(owner, key, name, samples, dof) {
  const flat = owner[key];
  if (!(flat instanceof Float64Array)) throw new Error(`series ${name} is not a float64 typed array`);
  if (ONE_PER_SAMPLE.has(name)) {
    if (flat.length !== samples) throw new Error(`series ${name} has ${flat.length} numbers for ${samples} samples`);
    return;
  }
  if (samples === 0) {
    owner[key] = [];
    return;
  }
  if (flat.length % samples) throw new Error(`series ${name} has ${flat.length} numbers, not a multiple of ${samples} samples`);
  const width = flat.length / samples;
  if (!FLATS.has(owner)) FLATS.set(owner, {});
  FLATS.get(owner)[key] = { flat, stride: width };
  let rows = null;
  Object.defineProperty(owner, key, {
    get: () => {
      if (!rows) {
        rows = rowsOf(flat, samples, width);
        if (name === 'mass_matrix' && dof > 0 && width === dof * dof) rows = rows.map((m) => rowsOf(m, dof, dof));
      }
      return rows;
    },
    // a series put in its place is a plain property, which column() then reads
    set: (value) => {
      delete FLATS.get(owner)[key];
      Object.defineProperty(owner, key, { value, writable: true, enumerable: true, configurable: true });
    },
    enumerable: true,
    configurable: true,
  });
}

// The energy response from its CBOR bytes, its series as views of them (see above: the bytes
// are rearranged, not to be used again); throws when the bytes are not such a document.
export function energyFromCbor(bytes) {
  const doc = decode(bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes));
  if (!doc || typeof doc !== 'object' || Array.isArray(doc)) throw new Error('the CBOR answer is not a map');
  if (doc.error) return doc; // an error document, as in JSON
  if (!(doc.time instanceof Float64Array)) throw new Error('the CBOR answer has no float64 time series');
  const samples = doc.time.length;
  const dof = doc.joints?.length ?? 0;
  for (const key of TOP) if (doc[key] != null) shape(doc, key, key, samples, dof);
  for (const key of ORDERED) {
    const byOrder = doc[key];
    if (byOrder == null) continue;
    if (typeof byOrder !== 'object' || Array.isArray(byOrder)) throw new Error(`series ${key} is not keyed by order`);
    for (const p of Object.keys(byOrder)) shape(byOrder, p, key, samples, dof);
  }
  Object.defineProperty(doc, ENCODING, { value: 'cbor' });
  return doc;
}

// The encoding the response came in: 'cbor' or 'json'.
export const encodingOf = (result) => result?.[ENCODING] ?? 'json';

// The samples of the [sample][…] series owner[key] as { length, at(i) } (which an Array has
// too): a CBOR sample's view made when asked for, without building every sample's.
export function samplesOf(owner, key) {
  const f = FLATS.get(owner)?.[key];
  if (!f) return owner[key];
  const { flat, stride } = f;
  return { length: flat.length / stride, at: (i) => flat.subarray(i * stride, (i + 1) * stride) };
}

// Column j of the [sample][j] series owner[key] (e.g. column(result, 'q', 1),
// column(result.generalized_force, '0', j)) as a decimate.js column: a CBOR series read in
// place, strided in its buffer; a JSON one's gathered from its nested arrays (kept: a result
// shown again, as the ghost, reuses it).
const GATHERED = new WeakMap(); // owner → Map(key → [column j])
export function column(owner, key, j) {
  const f = FLATS.get(owner)?.[key];
  if (f) return { data: f.flat, offset: j, stride: f.stride, length: f.flat.length / f.stride };
  if (!GATHERED.has(owner)) GATHERED.set(owner, new Map());
  const byKey = GATHERED.get(owner);
  if (!byKey.has(key)) byKey.set(key, []);
  return (byKey.get(key)[j] ??= whole(owner[key].map((r) => r[j])));
}

// Whether owner has the series `key` (without building a CBOR series' samples).
export const hasSeries = (owner, key) => !!FLATS.get(owner)?.[key] || owner?.[key] != null;

// The JSON document of a result: its numbers in nested arrays as the JSON answer has them
// (NaN and infinities as null, as JSON has them; −0 kept): what the exports write.
export function plainDocument(result) {
  if (!result) return result;
  const plain = (v) => {
    if (ArrayBuffer.isView(v)) return Array.from(v, (x) => (Number.isFinite(x) ? x : null));
    if (Array.isArray(v)) return v.map(plain);
    if (v && typeof v === 'object') return Object.fromEntries(Object.entries(v).map(([k, x]) => [k, plain(x)]));
    return v;
  };
  const doc = plain(result);
  // CBOR's units say how its series are encoded: not part of the JSON document
  if (encodingOf(result) === 'cbor' && doc.units) delete doc.units.encoding;
  return doc;
}

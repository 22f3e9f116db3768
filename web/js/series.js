// The energy response's series, from either of its encodings (README.md: the API):
//
// - JSON: nested arrays, time[sample], q[sample][joint], energy["p"][sample], …
// - CBOR (Accept: application/cbor): the same document, but every series is ONE RFC 8746
//   typed array (tag 86, float64 little endian; cbor-x decodes it to a Float64Array) of its
//   numbers sample by sample: q is [sample][joint] flattened, mass_matrix [sample][row][col].
//
// The page reads both the same way, result.q[i][j] and result.energy[p][i]: a CBOR series of
// one number per sample stays its Float64Array, the others become an Array of per-sample
// Float64Array.subarray views into the one decoded buffer (no copy); column() reads a joint's
// (or link's) column strided from that buffer. plainDocument() gives back the JSON document.
import { decode } from 'cbor-x';

const FLAT = Symbol('flat'); // an Array of rows: the flat Float64Array they view, and its stride
const ENCODING = Symbol('encoding');

// Series holding one value per sample, or [sample][…]; keyed by order ("0", "1", …) for those
// in ORDERED.
const TOP = ['time', 'q', 'qd', 'qdd', 'qddd', 'qdddd', 'q5', 'q6', 'q7', 'mass_matrix'];
const ORDERED = ['energy', 'energy_highest', 'energy_by_link', 'energy_gradient', 'generalized_force', 'equation_terms'];
const ONE_PER_SAMPLE = new Set(['time', 'energy', 'energy_highest']);

function rowsOf(flat, samples, width) {
  const rows = new Array(samples);
  for (let i = 0; i < samples; i++) rows[i] = flat.subarray(i * width, (i + 1) * width);
  Object.defineProperty(rows, FLAT, { value: { flat, stride: width } });
  return rows;
}

// A flat series of `samples` samples: the Float64Array itself for one value a sample, else its
// per-sample views (mass_matrix: each sample's rows too).
function shape(key, flat, samples, dof) {
  if (!(flat instanceof Float64Array)) throw new Error(`series ${key} is not a float64 typed array`);
  if (ONE_PER_SAMPLE.has(key)) {
    if (flat.length !== samples) throw new Error(`series ${key} has ${flat.length} numbers for ${samples} samples`);
    return flat;
  }
  if (samples === 0) return [];
  if (flat.length % samples) throw new Error(`series ${key} has ${flat.length} numbers, not a multiple of ${samples} samples`);
  const width = flat.length / samples;
  const rows = rowsOf(flat, samples, width);
  if (key === 'mass_matrix' && dof > 0 && width === dof * dof) return rows.map((m) => rowsOf(m, dof, dof));
  return rows;
}

// The energy response from its CBOR bytes, its series as views (see above); throws when the
// bytes are not such a document.
export function energyFromCbor(bytes) {
  const doc = decode(bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes));
  if (!doc || typeof doc !== 'object' || Array.isArray(doc)) throw new Error('the CBOR answer is not a map');
  if (doc.error) return doc; // an error document, as in JSON
  if (!(doc.time instanceof Float64Array)) throw new Error('the CBOR answer has no float64 time series');
  const samples = doc.time.length;
  const dof = doc.joints?.length ?? 0;
  for (const key of TOP) if (doc[key] != null) doc[key] = shape(key, doc[key], samples, dof);
  for (const key of ORDERED) {
    const byOrder = doc[key];
    if (byOrder == null) continue;
    if (typeof byOrder !== 'object' || Array.isArray(byOrder)) throw new Error(`series ${key} is not keyed by order`);
    for (const p of Object.keys(byOrder)) byOrder[p] = shape(key, byOrder[p], samples, dof);
  }
  Object.defineProperty(doc, ENCODING, { value: 'cbor' });
  return doc;
}

// The encoding the response came in: 'cbor' or 'json'.
export const encodingOf = (result) => result?.[ENCODING] ?? 'json';

// Column j of a [sample][j] series (rows of views, or JSON's nested arrays).
export function column(rows, j) {
  const f = rows?.[FLAT];
  if (!f) return rows.map((r) => r[j]);
  const { flat, stride } = f;
  const out = new Float64Array(rows.length);
  for (let i = 0, k = j; i < out.length; i++, k += stride) out[i] = flat[k];
  return out;
}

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

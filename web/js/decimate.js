// Min/max decimation of a chart's table for drawing: at 10,001 samples a chart a few hundred
// pixels wide would draw some 20 points per pixel per series. Of a table [x, y1, y2, …] of
// columns (below; x ascending, as uPlot has it; y may hold null or NaN: gaps), samples i0..i1
// are cut into `buckets` equal spans of x (one per pixel), and a bucket keeps, for every
// series, the sample of its smallest and of its largest value there. The samples kept are the union over
// the series, so every point drawn is a real sample of every series (x and y exact, the
// lines through them the true polyline's chords), every series' minimum and maximum are drawn
// exactly, and the first and last sample are kept. Smooth series are monotonic within a
// pixel, so they mostly share their extremes at its edges: 2–3 points a pixel in all.

// A column: { data, offset, stride, length }, value i at data[offset + i * stride]: a series'
// column read in place from its [sample][…] buffer (series.js column(); a copy would be fresh
// memory, which costs some 5 ms a MB to touch on the 2-core VM), or a whole array (whole()).
export const whole = (data) => ({ data, offset: 0, stride: 1, length: data.length });
export const valueAt = (col, i) => (i >= 0 && i < col.length ? col.data[col.offset + i * col.stride] : undefined);

// The indices to draw (ascending), or null when i0..i1 holds no more than two samples a
// bucket (nothing to gain: draw them all). keep[s]: series s is drawn as points (each one
// kept, not decimated).
export function decimate(table, buckets, i0 = 0, i1 = table[0].length - 1, keep = []) {
  if (i1 - i0 + 1 <= 2 * buckets) return null;
  const xs = table[0].data; // (x: a whole array)
  const x0 = xs[i0];
  const scale = buckets / (xs[i1] - x0 || 1);
  const out = [i0];
  const picked = [];
  for (let i = i0; i <= i1; ) {
    // the bucket of sample i ends before j, the first sample at or past the next one's start
    const b = Math.floor((xs[i] - x0) * scale);
    const end = b >= buckets - 1 ? Infinity : x0 + (b + 1) / scale;
    let j = i + 1;
    while (j <= i1 && xs[j] < end) j++;
    picked.length = 0;
    for (let s = 1; s < table.length; s++) {
      const { data, offset, stride } = table[s];
      let lo = -1, hi = -1, min = 0, max = 0;
      for (let k = i; k < j; k++) {
        const v = data[offset + k * stride];
        if (v == null || v !== v) continue; // a gap (null, or NaN from CBOR)
        if (keep[s]) picked.push(k);
        else {
          if (lo < 0 || v < min) (lo = k), (min = v);
          if (hi < 0 || v > max) (hi = k), (max = v);
        }
      }
      if (lo >= 0) picked.push(lo, hi);
    }
    picked.sort((a, b) => a - b);
    for (const k of picked) if (k > out[out.length - 1]) out.push(k);
    i = j;
  }
  if (out[out.length - 1] !== i1) out.push(i1);
  return out;
}

// n values of a column, the n-th at index(n), in an array typed as its data (a Float64Array
// cannot hold the gaps of a joined table).
function gather({ data, offset, stride }, n, index) {
  const out = ArrayBuffer.isView(data) ? new data.constructor(n) : new Array(n);
  for (let k = 0; k < n; k++) out[k] = data[offset + index(k) * stride];
  return out;
}

// The table's rows at the indices, as uPlot's data (an array a column).
export const pick = (table, indices) => table.map((col) => gather(col, indices.length, (k) => indices[k]));

// Every value of a column, as an array.
export const valuesOf = (col) => gather(col, col.length, (i) => i);

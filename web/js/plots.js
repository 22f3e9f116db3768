// The plots (uPlot): energies, per-link shares, generalized forces, joint motion and the
// accelerometer. One time cursor for all of them: the timeline sets it; hovering any chart
// moves the timeline (and so the arm and every other cursor). One time axis too: every chart
// spans the same times, and a zoom (drag) on one applies to all.
//
// A chart keeps its full table (`full`: every sample, what the legend reads and
// window.appell.plotted() gives) and draws it min/max-decimated to its width (decimate.js),
// decimated again for the range shown when zoomed and when resized. A chart made again the
// same way (the next Compute's) keeps its uPlot, given the new table.
import uPlot from 'uplot';
import { fmt, tick, prettyUnit, orderLabel, ORDER_NAMES, unitFor } from './format.js';
import { column, hasSeries } from './series.js';
import { decimate, pick, whole, valueAt, valuesOf } from './decimate.js';

export const PALETTE = ['#1f77b4', '#e8710a', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2', '#7f7f7f', '#bcbd22', '#17becf'];
const ORDER_COLORS = ['#2b6cb0', '#2f855a', '#c05621', '#9b2c2c', '#6b46c1', '#b83280', '#4a5568'];
const GHOST = '#8a94a3';
const FONT = '11px system-ui, -apple-system, "Segoe UI", Roboto, sans-serif';
const LABEL_FONT = '600 11px system-ui, -apple-system, "Segoe UI", Roboto, sans-serif';

function alpha(hex, a) {
  const n = parseInt(hex.slice(1), 16);
  return `rgba(${(n >> 16) & 255},${(n >> 8) & 255},${n & 255},${a})`;
}

function jointUnit(types, k) {
  const base = [...new Set(types.map((t) => (t === 'prismatic' ? 'm' : 'rad')))].join(' | ');
  return k === 0 ? base : `${base}/s${k > 1 ? '^' + k : ''}`;
}

const DERIVATIVES = [
  ['q', 'q', 0, 'position'],
  ['qd', 'q̇', 1, 'velocity'],
  ['qdd', 'q̈', 2, 'acceleration'],
  ['qddd', 'q⃛', 3, 'jerk'],
  ['qdddd', 'q⁗', 4, 'snap'],
];
const FORCE_NAMES = { 0: ['Q', 'generalized force'], 1: ['dQ/dt', 'force rate'], 2: ['d²Q/dt²', 'second force rate'] };

export class Plots {
  constructor(root, { onHoverTime }) {
    this.root = root;
    this.onHoverTime = onHoverTime;
    this.charts = []; // { id, u, el, body, key, full, … }
    this.reusable = null; // while charts are made: the former ones by id, { id: chart }
    this.placed = new Map(); // while charts are made: host → the last figure put in it
    this.t = 0;
    this.logScale = {}; // chart id -> bool
    this.highest = {}; // chart id -> bool: the highest-derivative part drawn
    this.shareOrder = null;
    this.shareMode = 'stacked';
    this.programmatic = false;
    this.zoomSync = false;
    this.zoom = null; // the time range shown, { min, max }, when zoomed
    this.extent = [0, 1]; // the times every chart spans (the current result's, the ghost's)
    this.hovered = null; // the uPlot under the mouse
    this.chartWidth = null; // the charts' width, read once (a layout) until the plots resize
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(root);
  }

  // Charts made again by make() (its addChart calls) out of the current ones `old`: those
  // it does not make are removed.
  remake(old, make) {
    this.reusable = new Map(old.map((c) => [c.id, c]));
    this.placed = new Map();
    try {
      make();
    } finally {
      for (const c of this.reusable.values()) {
        if (this.hovered === c.u) this.hovered = null;
        c.u.destroy();
        c.el.remove();
      }
      this.reusable = null;
    }
  }

  // result: the API response; ghost: { result, label } or null; label: the current one's name.
  render(result, ghost, label) {
    this.result = result;
    this.ghost = ghost;
    this.label = label;
    this.zoom = null;
    const old = this.charts;
    this.charts = [];
    this.remake(old, () => result && this.renderAll(result, ghost, label));
    if (!result) return;
    // one time axis: the span of every chart's times
    const xs = this.charts.map((c) => c.full[0].data);
    this.extent = [Math.min(...xs.map((x) => x[0])), Math.max(...xs.map((x) => x[x.length - 1]))];
    for (const c of this.charts) c.u.setScale('x', this.range());
    this.setCursorTime(this.t);
  }

  renderAll(result, ghost, label) {
    const time = result.time;
    const orders = Object.keys(result.energy ?? {}).sort((a, b) => a - b);

    // Energies, one chart per order, each with a log toggle; the ghost dashed.
    for (const p of orders) {
      const unit = prettyUnit(result.units?.energy?.[p]);
      const tables = [[time, result.energy[p], result.energy_highest?.[p] ?? result.energy[p]]];
      const series = [
        { label: label ?? 'current', stroke: ORDER_COLORS[p % ORDER_COLORS.length], width: 2, fill: alpha(ORDER_COLORS[p % ORDER_COLORS.length], 0.07) },
        { label: 'highest part', stroke: ORDER_COLORS[p % ORDER_COLORS.length], width: 1.2, dash: [2, 3], show: !!this.highest[`energy-${p}`] },
      ];
      if (ghost?.result?.energy?.[p]) {
        tables.push([ghost.result.time, ghost.result.energy[p]]);
        series.push({ label: ghost.label ?? 'previous', stroke: GHOST, width: 1.5, dash: [6, 4] });
      }
      this.addChart('energy-plots', {
        id: `energy-${p}`,
        title: `${orderLabel(p)} ${ORDER_NAMES[p] ?? ''}`,
        yLabel: `${orderLabel(p)} [${unit}]`,
        tables,
        series,
        logToggle: true,
        highestToggle: true,
        height: 104,
        peak: result.summary?.energy?.[p],
      });
    }

    // Per-link share of one order, stacked (bands between cumulative sums).
    const shareSelect = document.getElementById('share-order');
    const byLink = result.energy_by_link ?? {};
    const shareOrders = Object.keys(byLink).sort((a, b) => a - b);
    if ([...shareSelect.options].map((o) => o.value).join() !== shareOrders.join()) shareSelect.replaceChildren(...shareOrders.map((p) => new Option(orderLabel(p), p)));
    if (!shareOrders.includes(this.shareOrder)) this.shareOrder = shareOrders.includes('2') ? '2' : shareOrders[0];
    shareSelect.value = this.shareOrder ?? '';
    if (this.shareOrder != null) this.shareChart();

    // Generalized forces and their rates, one series per joint.
    const joints = result.joints;
    for (const k of Object.keys(result.generalized_force ?? {}).sort()) {
      const [sym, name] = FORCE_NAMES[k] ?? [`Q^(${k})`, `order ${k}`];
      this.addChart('force-plots', {
        id: `force-${k}`,
        title: `${sym} · ${name}`,
        yLabel: `${sym} [${prettyUnit(unitFor(result.units?.generalized_force?.[k], result.joint_types))}]`,
        tables: [[time, ...joints.map((_, j) => column(result.generalized_force, k, j))]],
        series: joints.map((name, j) => ({ label: name, stroke: PALETTE[j % PALETTE.length], width: 1.5 })),
      });
    }

    // Joint positions and their derivatives; the previous positions dashed (same joints only).
    const ghostQ = hasSeries(ghost?.result, 'q') && JSON.stringify(ghost.result.joints) === JSON.stringify(joints);
    for (const [key, sym, k, name] of DERIVATIVES) {
      if (!hasSeries(result, key)) continue;
      const tables = [[time, ...joints.map((_, j) => column(result, key, j))]];
      const series = joints.map((name, j) => ({ label: name, stroke: PALETTE[j % PALETTE.length], width: 1.5 }));
      if (key === 'q' && ghostQ) {
        tables.push([ghost.result.time, ...joints.map((_, j) => column(ghost.result, 'q', j))]);
        series.push(...joints.map((name, j) => ({ label: `${name} (prev.)`, stroke: alpha(PALETTE[j % PALETTE.length], 0.6), width: 1.2, dash: [5, 4] })));
      }
      this.addChart('motion-plots', {
        id: `motion-${key}`,
        title: `${sym} · ${name}`,
        yLabel: `${sym} [${prettyUnit(jointUnit(result.joint_types ?? [], k))}]`,
        tables,
        series,
      });
    }

    // The accelerometer: the model's reading, and the measurement when one was loaded.
    const sensor = result.sensor;
    document.getElementById('sensor-group').hidden = !sensor;
    if (sensor) {
      const unit = prettyUnit(sensor.unit ?? 'm/s^2');
      const tables = [[time, sensor.reading]];
      const series = [{ label: `model (${sensor.link})`, stroke: '#c05621', width: 2 }];
      if (sensor.measured) {
        tables.push([sensor.measured.time, sensor.measured.value]);
        series.push({ label: 'measured', stroke: '#1f77b4', width: 0, paths: () => null, points: { show: true, size: 5, fill: '#1f77b4' } });
        tables.push([sensor.measured.time, sensor.measured.model]);
        series.push({ label: 'model at measured times', stroke: '#c05621', width: 0, paths: () => null, points: { show: true, size: 4, fill: '#fff' }, show: false });
      }
      this.addChart('sensor-plots', {
        id: 'sensor',
        title: `accelerometer on ${sensor.link}${sensor.measured ? ` · RMSE ${fmt(sensor.measured.rmse, 3)} ${unit}, r = ${fmt(sensor.measured.correlation, 3)}` : ''}`,
        yLabel: `a [${unit}]`,
        tables,
        series,
      });
    }
  }

  // The share chart again (another order or mode chosen).
  renderShare() {
    const old = this.charts.filter((c) => c.id === 'share');
    this.charts = this.charts.filter((c) => c.id !== 'share');
    this.remake(old, () => this.shareChart());
    this.charts.find((c) => c.id === 'share')?.u.setScale('x', this.range());
    this.setCursorTime(this.t);
  }

  shareChart() {
    const result = this.result;
    const p = this.shareOrder;
    const links = result.links;
    const percent = this.shareMode === 'percent';
    const n = result.time.length;
    const raw = links.map((_, j) => column(result.energy_by_link, p, j));
    const totals = new Float64Array(n);
    for (const { data, offset, stride } of raw) for (let i = 0; i < n; i++) totals[i] += data[offset + i * stride];
    const cum = [];
    let acc = new Float64Array(n);
    for (const { data, offset, stride } of raw) {
      const next = new Float64Array(n);
      for (let i = 0; i < n; i++) {
        const v = data[offset + i * stride];
        next[i] = acc[i] + (percent ? (totals[i] > 0 ? (100 * v) / totals[i] : 0) : v);
      }
      cum.push((acc = next));
    }
    const series = links.map((name, j) => ({
      label: name,
      stroke: PALETTE[j % PALETTE.length],
      width: 1,
      // the legend shows each link's own share, not the running sum
      readout: (k) => {
        const own = valueAt(raw[j], k);
        return percent ? `${totals[k] > 0 ? ((100 * own) / totals[k]).toFixed(1) : '0'} %` : fmt(own, 3);
      },
    }));
    // series 1 fills down to zero; each next one fills the band down to the one below it
    series[0].fill = alpha(PALETTE[0], 0.45);
    const bands = links.slice(1).map((_, i) => ({ series: [i + 2, i + 1], fill: alpha(PALETTE[(i + 1) % PALETTE.length], 0.45) }));
    this.addChart('share-plots', {
      id: 'share',
      title: `${orderLabel(p)} by link${percent ? ' · share of the total' : ' · stacked'}`,
      yLabel: percent ? `share of ${orderLabel(p)} [%]` : `${orderLabel(p)} [${prettyUnit(result.units?.energy_by_link?.[p])}]`,
      tables: [[result.time, ...cum]],
      series,
      bands,
      yRange: percent ? [0, 100] : null,
    });
  }

  // Puts figure el in host after the one put there before it (none moved that is in place: a
  // move restyles the page).
  place(host, el) {
    const before = this.placed.get(host);
    if (before ? before.nextElementSibling !== el : host.firstElementChild !== el) before ? before.after(el) : host.prepend(el);
    this.placed.set(host, el);
  }

  // A chart of spec (id, title, yLabel, tables [[x, ys…], …] joined on x, each y an array or a
  // decimate.js column, series, …): the former chart of its id when it was made the same way,
  // its data replaced, else a new one.
  addChart(hostId, spec) {
    const host = document.getElementById(hostId);
    const log = !!this.logScale[spec.id];
    const holes = !sameTimes(spec.tables); // (joined on the union of the tables' times)
    let full = joined(spec.tables, !holes);
    // (Array.from: a series may be a Float64Array, which cannot hold the gaps)
    // (a joined table's holes, undefined, kept as such: sampleAtCursor steps over them)
    if (log) full = [full[0], ...full.slice(1).map((col) => whole(Array.from(valuesOf(col), (v) => (v === undefined ? v : v > 0 ? v : null))))];
    // what makes the uPlot (functions aside: a series' `readout` is read from the chart)
    const key = JSON.stringify([spec.title, spec.yLabel, spec.series, spec.bands, spec.yRange, spec.height, spec.logToggle, spec.highestToggle, log]);
    const former = this.reusable?.get(spec.id);
    this.reusable?.delete(spec.id);
    if (former?.key === key) {
      Object.assign(former, { full, holes, readouts: spec.series.map((s) => s.readout) });
      const peak = former.el.querySelector('.chart-peak');
      if (peak && spec.peak) this.showPeak(peak, spec.peak);
      this.place(host, former.el);
      former.u.setData(this.shown(former));
      this.charts.push(former);
      return former.u;
    }
    if (former) {
      if (this.hovered === former.u) this.hovered = null;
      former.u.destroy();
      former.el.remove();
    }
    const el = document.createElement('figure');
    el.className = 'chart';
    el.dataset.chart = spec.id;
    const head = document.createElement('figcaption');
    head.innerHTML = `<span class="chart-title"></span>`;
    head.firstChild.textContent = spec.title;
    if (spec.peak) {
      const peak = document.createElement('span');
      peak.className = 'chart-peak';
      this.showPeak(peak, spec.peak);
      head.append(peak);
    }
    if (spec.highestToggle) {
      const b = document.createElement('button');
      b.type = 'button';
      b.className = 'chip highest-toggle';
      b.textContent = 'highest';
      b.title = 'Also draw the part of the energy that contains the highest derivative q^(p+1) (the paper\'s eq. 21, 33, 34)';
      b.setAttribute('aria-pressed', String(!!this.highest[spec.id]));
      b.addEventListener('click', () => {
        this.highest[spec.id] = !this.highest[spec.id];
        b.setAttribute('aria-pressed', String(this.highest[spec.id]));
        const c = this.charts.find((c) => c.id === spec.id);
        c?.u.setSeries(2, { show: this.highest[spec.id] });
        c?.u.root.querySelectorAll('.u-legend .u-series')[2]?.classList.toggle('hidden-series', !this.highest[spec.id]);
      });
      head.append(b);
    }
    if (spec.logToggle) {
      const b = document.createElement('button');
      b.type = 'button';
      b.className = 'chip log-toggle';
      b.textContent = 'log';
      b.setAttribute('aria-pressed', String(!!this.logScale[spec.id]));
      b.title = 'Logarithmic y axis';
      b.addEventListener('click', () => {
        this.logScale[spec.id] = !this.logScale[spec.id];
        this.render(this.result, this.ghost, this.label);
      });
      head.append(b);
    }
    el.append(head);
    const body = document.createElement('div');
    el.append(body);
    this.place(host, el);

    // every chart is as wide as the first (one column): no layout read per chart
    const width = (this.chartWidth ??= Math.max(200, body.clientWidth || host.clientWidth || 400));
    // series drawn as points keep every one (decimation is for lines)
    const c = { id: spec.id, el, body, key, full, holes, readouts: spec.series.map((s) => s.readout), keep: [false, ...spec.series.map((s) => !!s.points?.show)], buckets: bucketsFor(width) };
    // the legend: series s's sample nearest the cursor, at full resolution (not the decimated point)
    const readout = (s, format) => (u, v, si, idx) => {
      const k = idx == null || !c.u ? null : this.sampleAtCursor(c, s);
      return k == null ? '—' : format(k);
    };
    const opts = {
      width,
      height: spec.height ?? 132,
      pxAlign: 1,
      scales: {
        x: { time: false },
        y: log ? { distr: 3, log: 10, range: (u, min, max) => logRange(max) } : spec.yRange ? { range: spec.yRange } : { range: (u, min, max) => padRange(min, max) },
      },
      axes: [
        { label: 't [s]', labelSize: 13, labelFont: LABEL_FONT, font: FONT, size: 26, gap: 2, values: (u, vals) => vals.map(tick), grid: { stroke: '#e6e9ee', width: 1 }, ticks: { stroke: '#c9cfd6', width: 1, size: 4 } },
        { label: spec.yLabel, labelSize: 16, labelFont: LABEL_FONT, font: FONT, size: 50, gap: 3, values: (u, vals) => (log ? sparse(vals) : vals.map(tick)), ...(log ? {} : { splits: linearSplits }), grid: { stroke: '#e6e9ee', width: 1 }, ticks: { stroke: '#c9cfd6', width: 1, size: 4 } },
      ],
      series: [
        { label: 't', value: readout(0, (k) => `${valueAt(c.full[0], k).toFixed(3)} s`) },
        ...spec.series.map(({ readout: own, ...s }, i) => ({
          spanGaps: true,
          points: { show: false },
          ...s,
          value: readout(i + 1, (k) => c.readouts[i]?.(k) ?? fmt(valueAt(c.full[i + 1], k), 4)),
          ...(log ? { fill: undefined } : {}),
        })),
      ],
      bands: spec.bands,
      cursor: {
        y: false,
        drag: { x: true, y: false, setScale: true },
        points: { size: 6 },
        // double-click: every chart back to the whole time range (uPlot's own would fit this
        // chart to the samples it draws, which a zoom decimated to the range shown)
        bind: { dblclick: () => (e) => e.button === 0 && this.zoom && this.setZoom(null) },
      },
      legend: { live: true },
      hooks: {
        setCursor: [(u) => this.onCursor(u)],
        setScale: [(u, key) => this.onScale(u, key)],
        // drawn (the first time, or on another time axis or size): the cursor at the timeline's time
        draw: [() => this.placeCursor(c)],
      },
    };
    const u = (c.u = new uPlot(opts, this.shown(c), body));
    if (spec.highestToggle && !this.highest[spec.id]) u.root.querySelectorAll('.u-legend .u-series')[2]?.classList.add('hidden-series');
    u.over.addEventListener('mouseenter', () => (this.hovered = u));
    u.over.addEventListener('mouseleave', () => {
      this.hovered = null;
      // the mouse left the chart: put its cursor back at the timeline's time
      requestAnimationFrame(() => this.setCursorTime(this.t));
    });
    this.charts.push(c);
    // the axis labels are drawn on the canvas; the figure names them too (and the tests read them)
    el.dataset.axes = JSON.stringify(u.axes.map((a) => a.label));
    el.setAttribute('aria-label', `${spec.title}: ${u.axes.map((a) => a.label).join(' against ')}`);
    return u;
  }

  showPeak(el, peak) {
    const text = `peak ${fmt(peak.peak)} @ ${fmt(peak.peak_time)} s`;
    const title = `peak ${peak.peak} at t = ${peak.peak_time} s; integral ${peak.integral}`;
    // (unchanged, left alone: a text set restyles the page)
    if (el.textContent !== text) el.textContent = text;
    if (el.title !== title) el.title = title;
  }

  // The mouse over a chart moves the timeline. (uPlot reports cursor moves of its own too, e.g.
  // at a chart's first draw: not the user's.)
  onCursor(u) {
    if (this.programmatic || this.hovered !== u) return;
    const left = u.cursor.left;
    if (left == null || left < 0) return;
    const t = u.posToVal(left, 'x');
    if (Number.isFinite(t)) this.onHoverTime?.(t);
  }

  // The time range shown: the zoom's, or every chart's whole span.
  range() {
    return this.zoom ? { ...this.zoom } : { min: this.extent[0], max: this.extent[1] };
  }

  // What chart c draws: its full table over the range shown (and the sample beyond each end of
  // it, for the lines to reach the edges), decimated to its width.
  shown(c) {
    const x = c.full[0].data;
    let first = 0, last = x.length - 1;
    if (this.zoom) {
      first = searchSorted(x, this.zoom.min);
      last = searchSorted(x, this.zoom.max, true) - 1;
    }
    const decimated = decimate(c.full, c.buckets, first, last, c.keep);
    c.decimated = !!decimated;
    const from = Math.max(0, first - 1), to = Math.min(x.length - 1, last + 1);
    const indices = decimated ?? Array.from({ length: to - from + 1 }, (_, k) => from + k);
    if (decimated && first > 0) indices.unshift(first - 1);
    if (decimated && last < x.length - 1) indices.push(last + 1);
    return pick(c.full, indices);
  }

  // Chart c drawn again for the range shown (after a zoom, or at another width: size), at
  // once: in uPlot's batch() its commit, and so its setScale hook, runs within, where
  // zoomSync tells onScale that this is no zoom of the user's.
  redraw(c, size = null) {
    this.zoomSync = true;
    try {
      c.u.batch(() => {
        if (size) c.u.setSize(size);
        c.u.setData(this.shown(c), false);
        c.u.setScale('x', this.range());
      });
    } finally {
      this.zoomSync = false;
    }
  }

  // A zoom (drag) on one chart applies to all of them; double-click resets (setZoom(null)).
  onScale(u, key) {
    if (key !== 'x' || this.zoomSync || this.programmatic) return;
    const { min, max } = u.scales.x;
    const zoom = min <= this.extent[0] && max >= this.extent[1] ? null : { min, max };
    // a chart's own first draw (or any redraw at the range shown) is no zoom
    if (zoom?.min === this.zoom?.min && zoom?.max === this.zoom?.max) return;
    // uPlot fires this hook inside u's own commit (setScales()), which would drop the data and
    // scale set on u now and draw its new data at the old data's indices: zoom once it is done
    queueMicrotask(() => this.setZoom(zoom));
  }

  setZoom(zoom) {
    this.zoom = zoom;
    for (const c of this.charts) this.redraw(c);
    this.setCursorTime(this.t);
  }

  // The row of chart c's full table nearest its cursor (s = 0), or the row of series s's own
  // sample nearest it: a table joined of tables on other times (the ghost's, a measurement's)
  // has no value (undefined) for s in the rows of the others' times, so the rows are stepped
  // out from the nearest one each way to s's nearest sample on either side.
  sampleAtCursor(c, s = 0) {
    const x = c.full[0].data;
    const t = c.u.posToVal(c.u.cursor.left, 'x');
    if (!(x.length > 0) || !Number.isFinite(t)) return null;
    const nearer = (a, b) => (b < x.length && (a < 0 || x[b] - t < t - x[a]) ? b : a); // ties: a, the earlier
    const k = searchSorted(x, t);
    const row = nearer(k - 1, k);
    const col = c.full[s];
    if (s === 0 || valueAt(col, row) !== undefined) return row;
    let a = k - 1, b = k;
    while (a >= 0 && valueAt(col, a) === undefined) a--;
    while (b < x.length && valueAt(col, b) === undefined) b++;
    return a < 0 && b >= x.length ? null : nearer(a, b);
  }

  setCursorTime(t) {
    this.t = t;
    for (const c of this.charts) this.placeCursor(c);
  }

  // Chart c's cursor at the timeline's time, once it has a time axis (from its first draw on;
  // placed again at each draw, its axis and size then final).
  placeCursor(c) {
    const u = c.u;
    if (u.scales.x.min == null) return;
    this.programmatic = true;
    try {
      u.setCursor({ left: u.valToPos(this.t, 'x'), top: u.bbox.height / (2 * (window.devicePixelRatio || 1)) });
      // uPlot updates the legend when the cursor reaches another point it draws; the legend
      // reads the full table, whose nearest sample (a series' own, in a joined one) may change
      // in between
      if (c.decimated || c.holes) u.setLegend();
    } finally {
      this.programmatic = false;
    }
  }

  // A chart's legend: the index in its full table of the sample it shows (nearest the cursor),
  // that sample's values (time first) and the legend's texts (series by series).
  readout(id) {
    const c = this.charts.find((c) => c.id === id);
    if (!c) return null;
    const k = c.u.cursor.left >= 0 ? this.sampleAtCursor(c) : null;
    return {
      index: k,
      // (each series' at its own nearest sample: see sampleAtCursor)
      values: k == null ? null : c.full.map((col, s) => valueAt(col, this.sampleAtCursor(c, s)) ?? null),
      legend: [...c.u.root.querySelectorAll('.u-legend .u-series .u-value')].map((e) => e.textContent),
    };
  }

  // Each chart's cursor, read back from uPlot: { chart id: time in s }.
  cursorTimes() {
    const out = {};
    for (const c of this.charts) {
      const left = c.u.cursor.left;
      out[c.id] = left == null || left < 0 ? null : c.u.posToVal(left, 'x');
    }
    return out;
  }

  resize() {
    this.chartWidth = null;
    // (every width read before any chart is redrawn, which resizes it at once: one layout)
    const widths = this.charts.map((c) => c.body.clientWidth);
    for (const [n, c] of this.charts.entries()) {
      const w = widths[n];
      if (w > 0 && Math.abs(w - c.u.width) > 1) {
        c.buckets = bucketsFor(w);
        this.redraw(c, { width: w, height: c.u.height });
      }
    }
    this.setCursorTime(this.t);
  }
}

// Tables [[x, ys…], …] (each y an array or a decimate.js column) as one table of columns on
// the union of their x (uPlot.join); on the same x (the ghost of a move sampled alike), the
// columns are kept as they are.
function joined(tables, same = sameTimes(tables)) {
  const x = tables[0][0];
  const asColumn = (y) => (Array.isArray(y) || ArrayBuffer.isView(y) ? whole(y) : y);
  if (same) return [whole(x), ...tables.flatMap(([, ...ys]) => ys.map(asColumn))];
  return uPlot.join(tables.map(([t, ...ys]) => [t, ...ys.map((y) => valuesOf(asColumn(y)))])).map(whole);
}

// Whether tables [[x, ys…], …] are all on the same x.
function sameTimes(tables) {
  const x = tables[0][0];
  return tables.every(([t]) => t === x || (t.length === x.length && t.every((v, i) => v === x[i])));
}

// Decimation buckets for a chart `width` CSS pixels wide: one a device pixel.
const bucketsFor = (width) => Math.ceil(width * (window.devicePixelRatio || 1));

// The first index of ascending xs whose value is ≥ x (after: > x); xs.length if none.
function searchSorted(xs, x, after = false) {
  let lo = 0, hi = xs.length;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (after ? xs[mid] <= x : xs[mid] < x) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

// A log axis over five decades below the largest value (the move's rest ends go to zero).
function logRange(max) {
  const top = 10 ** Math.ceil(Math.log10(max > 0 ? max : 1));
  return [top / 1e5, top];
}

// Log-axis labels: at most four, at whole decades.
function sparse(vals) {
  const every = Math.max(1, Math.ceil(vals.length / 4));
  return vals.map((v, i) => ((vals.length - 1 - i) % every === 0 ? tick(v) : ''));
}

// A linear y axis's ticks: steps of 1, 2, 2.5 or 5 × 10^k, the smallest about 28 px apart or
// more, else the largest closer that leaves two ticks within the range (uPlot's own left a
// chart 80 px high with one tick, or none, at 4e14); the range's ends where it is a few
// rounding steps of its values wide (no step tells its ticks apart).
export function linearSplits(u, axisIdx, min, max) {
  if (!(max > min)) return [min];
  const count = Math.max(3, Math.floor(u.bbox.height / devicePixelRatio / 28));
  const raw = (max - min) / count;
  const decade = 10 ** Math.floor(Math.log10(raw));
  const steps = [0.1, 0.2, 0.25, 0.5, 1, 2, 2.5, 5, 10].map((m) => m * decade);
  for (let i = steps.findIndex((s) => s >= raw * (1 - 1e-12)); i >= 0; i--) {
    const first = Math.ceil(min / steps[i] - 1e-9), last = Math.floor(max / steps[i] + 1e-9);
    if (Math.max(Math.abs(first), Math.abs(last)) > 2 ** 52) break;
    if (last > first) return Array.from({ length: last - first + 1 }, (_, k) => (first + k) * steps[i]);
  }
  return [min, max];
}

function padRange(min, max) {
  if (min == null || max == null) return [0, 1];
  if (min === max) {
    const d = Math.abs(min) > 0 ? Math.abs(min) * 0.1 : 1;
    return [min - d, max + d];
  }
  const pad = (max - min) * 0.06;
  const lo = min >= 0 && min - pad < 0 ? 0 : min - pad;
  return uPlot.rangeNum(lo, max + pad, 0, true);
}

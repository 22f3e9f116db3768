// The plots (uPlot): energies, per-link shares, generalized forces, joint motion and the
// accelerometer. One time cursor for all of them: the timeline sets it; hovering any chart
// moves the timeline (and so the arm and every other cursor).
import uPlot from 'uplot';
import { fmt, tick, prettyUnit, orderLabel, ORDER_NAMES, unitFor } from './format.js';
import { column } from './series.js';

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
    this.charts = []; // { id, u, el }
    this.t = 0;
    this.logScale = {}; // chart id -> bool
    this.highest = {}; // chart id -> bool: the highest-derivative part drawn
    this.shareOrder = null;
    this.shareMode = 'stacked';
    this.programmatic = false;
    this.zoomSync = false;
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(root);
  }

  clear() {
    for (const c of this.charts) c.u.destroy();
    this.charts = [];
    for (const id of ['energy-plots', 'share-plots', 'force-plots', 'motion-plots', 'sensor-plots'])
      document.getElementById(id).replaceChildren();
  }

  // result: the API response; ghost: { result, label } or null; label: the current one's name.
  render(result, ghost, label) {
    this.result = result;
    this.ghost = ghost;
    this.label = label;
    this.clear();
    if (!result) return;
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
    shareSelect.replaceChildren(...shareOrders.map((p) => new Option(orderLabel(p), p)));
    if (!shareOrders.includes(this.shareOrder)) this.shareOrder = shareOrders.includes('2') ? '2' : shareOrders[0];
    shareSelect.value = this.shareOrder ?? '';
    if (this.shareOrder != null) this.renderShare();

    // Generalized forces and their rates, one series per joint.
    const joints = result.joints;
    for (const k of Object.keys(result.generalized_force ?? {}).sort()) {
      const rows = result.generalized_force[k];
      const [sym, name] = FORCE_NAMES[k] ?? [`Q^(${k})`, `order ${k}`];
      this.addChart('force-plots', {
        id: `force-${k}`,
        title: `${sym} · ${name}`,
        yLabel: `${sym} [${prettyUnit(unitFor(result.units?.generalized_force?.[k], result.joint_types))}]`,
        tables: [[time, ...joints.map((_, j) => column(rows, j))]],
        series: joints.map((name, j) => ({ label: name, stroke: PALETTE[j % PALETTE.length], width: 1.5 })),
      });
    }

    // Joint positions and their derivatives; the previous positions dashed (same joints only).
    const ghostQ = ghost?.result?.q && JSON.stringify(ghost.result.joints) === JSON.stringify(joints);
    for (const [key, sym, k, name] of DERIVATIVES) {
      if (!result[key]) continue;
      const tables = [[time, ...joints.map((_, j) => column(result[key], j))]];
      const series = joints.map((name, j) => ({ label: name, stroke: PALETTE[j % PALETTE.length], width: 1.5 }));
      if (key === 'q' && ghostQ) {
        tables.push([ghost.result.time, ...joints.map((_, j) => column(ghost.result.q, j))]);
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
    this.setCursorTime(this.t);
  }

  renderShare() {
    const result = this.result;
    const p = this.shareOrder;
    const host = document.getElementById('share-plots');
    for (const c of this.charts.filter((c) => c.el.parentElement === host)) c.u.destroy();
    this.charts = this.charts.filter((c) => c.el.parentElement !== host);
    host.replaceChildren();
    const rows = result.energy_by_link[p];
    const links = result.links;
    const percent = this.shareMode === 'percent';
    const n = rows.length;
    const raw = links.map((_, j) => column(rows, j));
    const totals = new Float64Array(n);
    for (const col of raw) for (let i = 0; i < n; i++) totals[i] += col[i];
    const cum = [];
    let acc = new Float64Array(n);
    raw.forEach((col) => {
      const next = new Float64Array(n);
      for (let i = 0; i < n; i++) next[i] = acc[i] + (percent ? (totals[i] > 0 ? (100 * col[i]) / totals[i] : 0) : col[i]);
      cum.push((acc = next));
    });
    const series = links.map((name, j) => ({
      label: name,
      stroke: PALETTE[j % PALETTE.length],
      width: 1,
      // the legend shows each link's own share, not the running sum
      value: (u, v, si, idx) => {
        if (idx == null) return '—';
        const own = raw[j][idx];
        return percent ? `${totals[idx] > 0 ? ((100 * own) / totals[idx]).toFixed(1) : '0'} %` : fmt(own, 3);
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
    this.setCursorTime(this.t);
  }

  addChart(hostId, spec) {
    const host = document.getElementById(hostId);
    const el = document.createElement('figure');
    el.className = 'chart';
    el.dataset.chart = spec.id;
    const head = document.createElement('figcaption');
    head.innerHTML = `<span class="chart-title"></span>`;
    head.firstChild.textContent = spec.title;
    if (spec.peak) {
      const peak = document.createElement('span');
      peak.className = 'chart-peak';
      peak.textContent = `peak ${fmt(spec.peak.peak)} @ ${fmt(spec.peak.peak_time)} s`;
      peak.title = `peak ${spec.peak.peak} at t = ${spec.peak.peak_time} s; integral ${spec.peak.integral}`;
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
    host.append(el);

    const log = !!this.logScale[spec.id];
    let data = spec.tables.length > 1 ? uPlot.join(spec.tables) : spec.tables[0];
    // (Array.from: a series may be a Float64Array, which cannot hold the gaps)
    if (log) data = [data[0], ...data.slice(1).map((s) => Array.from(s, (v) => (v != null && v > 0 ? v : null)))];
    const width = Math.max(200, body.clientWidth || host.clientWidth || 400);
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
        { label: spec.yLabel, labelSize: 16, labelFont: LABEL_FONT, font: FONT, size: 50, gap: 3, values: (u, vals) => (log ? sparse(vals) : vals.map(tick)), grid: { stroke: '#e6e9ee', width: 1 }, ticks: { stroke: '#c9cfd6', width: 1, size: 4 } },
      ],
      series: [
        { label: 't', value: (u, v) => (v == null ? '—' : `${v.toFixed(3)} s`) },
        ...spec.series.map((s) => ({ spanGaps: true, value: (u, v) => fmt(v, 4), points: { show: false }, ...s, ...(log ? { fill: undefined } : {}) })),
      ],
      bands: spec.bands,
      cursor: {
        y: false,
        drag: { x: true, y: false, setScale: true },
        points: { size: 6 },
      },
      legend: { live: true },
      hooks: {
        setCursor: [(u) => this.onCursor(u)],
        setScale: [(u, key) => this.onScale(u, key)],
      },
    };
    const u = new uPlot(opts, data, body);
    if (spec.highestToggle && !this.highest[spec.id]) u.root.querySelectorAll('.u-legend .u-series')[2]?.classList.add('hidden-series');
    this.charts.push({ id: spec.id, u, el, body });
    // the axis labels are drawn on the canvas; the figure names them too (and the tests read them)
    el.dataset.axes = JSON.stringify(u.axes.map((a) => a.label));
    el.setAttribute('aria-label', `${spec.title}: ${u.axes.map((a) => a.label).join(' against ')}`);
    return u;
  }

  onCursor(u) {
    if (this.programmatic) return;
    const left = u.cursor.left;
    if (left == null || left < 0) {
      // the mouse left the chart: put its cursor back at the timeline's time
      requestAnimationFrame(() => this.setCursorTime(this.t));
      return;
    }
    const t = u.posToVal(left, 'x');
    if (Number.isFinite(t)) this.onHoverTime?.(t);
  }

  // A zoom (drag) on one chart applies to all of them; double-click resets.
  onScale(u, key) {
    if (key !== 'x' || this.zoomSync || this.programmatic) return;
    this.zoomSync = true;
    const { min, max } = u.scales.x;
    for (const c of this.charts) if (c.u !== u) c.u.setScale('x', { min, max });
    this.zoomSync = false;
    this.setCursorTime(this.t);
  }

  setCursorTime(t) {
    this.t = t;
    this.programmatic = true;
    try {
      for (const c of this.charts) {
        const left = c.u.valToPos(t, 'x');
        c.u.setCursor({ left, top: c.u.bbox.height / (2 * (window.devicePixelRatio || 1)) });
      }
    } finally {
      this.programmatic = false;
    }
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
    for (const c of this.charts) {
      const w = c.body.clientWidth;
      if (w > 0 && Math.abs(w - c.u.width) > 1) c.u.setSize({ width: w, height: c.u.height });
    }
    this.setCursorTime(this.t);
  }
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

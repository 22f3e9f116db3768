// The trajectory editor: joints table with pose sliders, start/goal or waypoints, duration,
// degree, a forward simulation (order, initial state, a law of the generalized force or its
// rates), payload and accelerometer. It turns its fields into an energy request and back;
// keys it has no field for (gravity, orders, inertia, end derivatives…) are kept from the
// request it was last given.
import { fmt, escapeHtml, jointNameCell } from './format.js';

const clone = (x) => (x === undefined ? undefined : JSON.parse(JSON.stringify(x)));
const $ = (id) => document.getElementById(id);

function jointRange(j) {
  const prismatic = j.type === 'prismatic';
  const lo = j.limits?.lower, hi = j.limits?.upper;
  return {
    min: Number.isFinite(lo) ? lo : prismatic ? -1 : -Math.PI,
    max: Number.isFinite(hi) ? hi : prismatic ? 1 : Math.PI,
    limited: Number.isFinite(lo) && Number.isFinite(hi),
    unit: prismatic ? 'm' : 'rad',
  };
}

// The points of a joint_trajectory request's message (a DisplayTrajectory: of its first trajectory).
function rosPoints(tr) {
  const m = tr.message ?? {};
  return (m.trajectory?.[0]?.joint_trajectory ?? m).points?.length ?? '?';
}

// A recorded move's first and last positions, in the model's joint order (`names`), and its
// duration: what a polynomial or waypoint move chosen instead starts from. A joint a
// JointTrajectory's points do not give is at its trajectory_start (a MoveIt plan's), one that
// JointState messages give is at the first and last message that names it (publishers merged),
// any other at 0. Null for other moves.
function recordedEnds(tr, names) {
  const seconds = (d) => Number(d?.sec ?? d?.secs ?? 0) + Number(d?.nanosec ?? d?.nsecs ?? 0) * 1e-9;
  const valueOf = (given, values, n) => {
    const i = (given ?? []).indexOf(n);
    return i >= 0 && Number.isFinite(values?.[i]) ? values[i] : undefined;
  };
  if (tr.type === 'joint_trajectory') {
    const m = tr.message ?? {};
    const jt = m.trajectory?.[0]?.joint_trajectory ?? m;
    const points = jt.points ?? [];
    if (!points.length) return null;
    const held = m.trajectory_start?.joint_state ?? {};
    const at = (point, n) => valueOf(jt.joint_names, point.positions, n) ?? valueOf(held.name, held.position, n) ?? 0;
    return { start: names.map((n) => at(points[0], n)), goal: names.map((n) => at(points[points.length - 1], n)),
      duration: seconds(points[points.length - 1].time_from_start) - seconds(points[0].time_from_start) };
  }
  if (tr.type === 'samples' && tr.joint_states?.length) {
    const states = tr.joint_states;
    const first = (n, list) => list.map((s) => valueOf(s.name, s.position, n)).find((v) => v !== undefined) ?? 0;
    const reversed = states.slice().reverse();
    return { start: names.map((n) => first(n, states)), goal: names.map((n) => first(n, reversed)),
      duration: seconds(states[states.length - 1].header?.stamp) - seconds(states[0].header?.stamp) };
  }
  return null;
}

const round = (v, d = 4) => (Number.isFinite(v) ? Number(v.toFixed(d)) : v);

// Number fields show 4 decimals but keep the exact value they were given (π stays π in the
// request) until the user types another one.
function setNum(input, v) {
  if (typeof v === 'number' && Number.isFinite(v)) {
    input.value = String(round(v, 4));
    input.dataset.exact = String(v);
  } else {
    input.value = v == null ? '' : String(v);
    delete input.dataset.exact;
  }
}
function num(input) {
  if (input.value.trim() === '') return null;
  const shown = Number(input.value);
  const exact = input.dataset.exact != null ? Number(input.dataset.exact) : NaN;
  return Number.isFinite(exact) && round(exact, 4) === shown ? exact : shown;
}

// A simulation's law at order p: the generalized force (p = 1) or its (p − 1)-th time derivative.
export const LAW_KEYS = { 1: 'generalized_force', 2: 'generalized_force_rate', 3: 'generalized_force_rate2' };
const LAW_NAMES = { 1: 'torque/force τ', 2: 'its rate dτ/dt', 3: 'its second rate d²τ/dt²' };
const LAW_UNITS = { 1: '', 2: '/s', 3: '/s²' };
const STATE_KEYS = ['q', 'qd', 'qdd', 'qddd'];
const STATE_NAMES = { q: 'q', qd: 'q̇', qdd: 'q̈', qddd: 'q⃛' };
const STATE_UNITS = { q: '', qd: '/s', qdd: '/s²', qddd: '/s³' };
const LAW_KINDS = [
  ['constant', 'constant', 'one value for the whole duration'],
  ['ramp', 'ramp', 'value at t = 0 and slope per s: sent as the polynomial [a, b]'],
  ['polynomial', 'polynomial', 'coefficients c0, c1, c2 … of c0 + c1 t + c2 t² …, comma-separated'],
];

// "1, -2.5 0.3" -> [1, -2.5, 0.3]; a token that is no number is sent as it is, for the server to name.
function parseList(text) {
  return String(text ?? '')
    .split(/[\s,;]+/)
    .filter(Boolean)
    .map((x) => (Number.isFinite(Number(x)) ? Number(x) : x));
}

const defaultLawRow = () => ({ kind: 'constant', value: 0, slope: 0, coeffs: '0' });

// One joint's law row from the coefficients of a request's polynomial (or constant) law.
function lawRow(coeffs) {
  const c = Array.isArray(coeffs) ? coeffs : [coeffs ?? 0];
  if (c.length <= 1) return { kind: 'constant', value: c[0] ?? 0, slope: 0, coeffs: String(c[0] ?? 0) };
  if (c.length === 2) return { kind: 'ramp', value: c[0], slope: c[1], coeffs: c.join(', ') };
  return { kind: 'polynomial', value: c[0], slope: c[1], coeffs: c.join(', ') };
}

function rowCoefficients(r) {
  if (r.kind === 'constant') return [r.value];
  if (r.kind === 'ramp') return [r.value, r.slope];
  return parseList(r.coeffs);
}

export class Editor {
  constructor({ onPose, onChange }) {
    this.onPose = onPose;
    this.onChange = onChange;
    this.model = null;
    this.base = {};
    this.sensorMeasured = null;
    this.vec3($('payload-com'), '/payload/com', [0, 0, 0]);
    this.vec3($('sensor-point'), '/sensor/point', [0, 0, 0]);
    this.vec3($('sensor-axis'), '/sensor/axis', [0, 0, 1]);
    $('traj-type').addEventListener('change', () => this.onTypeChange());
    $('wp-add').addEventListener('click', () => this.addWaypoint());
    $('wp-remove').addEventListener('click', () => this.removeWaypoint());
    $('sim-order').addEventListener('change', () => {
      this.ensureSim().order = Number($('sim-order').value);
      this.renderSim();
      this.changed();
    });
    $('sim-q-pose').addEventListener('click', () => {
      this.ensureSim().initial.q = this.poseQ();
      this.renderSim();
      this.changed();
    });
    $('sim-zero-rates').addEventListener('click', () => {
      const sim = this.ensureSim();
      for (const k of STATE_KEYS.slice(1)) sim.initial[k] = sim.initial[k].map(() => 0);
      this.renderSim();
      this.changed();
    });
    for (const id of ['sim-duration', 'sim-tolerance', 'traj-duration', 'traj-samples']) $(id).addEventListener('input', () => this.changed());
    $('traj-degree').addEventListener('change', () => this.changed());
    $('sensor-csv').addEventListener('change', (e) => this.loadCsv(e.target.files?.[0]));
    $('sensor-csv-clear').addEventListener('click', () => this.setMeasured(null));
    for (const id of ['payload-on', 'payload-link', 'payload-mass', 'sensor-on', 'sensor-link'])
      $(id).addEventListener('change', () => this.changed());
    document.querySelector('#editor').addEventListener('input', (e) => {
      if (e.target.closest('.vec3')) this.changed();
    });
    $('payload-on').addEventListener('change', () => this.syncEnabled());
    $('sensor-on').addEventListener('change', () => this.syncEnabled());
  }

  vec3(host, pointer, values) {
    host.replaceChildren(
      ...values.map((v, k) => {
        const input = document.createElement('input');
        input.type = 'number';
        input.step = '0.001';
        input.value = String(v);
        input.dataset.field = `${pointer}/${k}`;
        input.dataset.errorHost = pointer;
        input.setAttribute('aria-label', `${pointer} ${'xyz'[k]}`);
        const label = document.createElement('label');
        label.className = 'vec-item';
        label.append('xyz'[k], input);
        return label;
      }),
    );
  }

  readVec3(host) {
    return [...host.querySelectorAll('input')].map(num);
  }

  writeVec3(host, v) {
    [...host.querySelectorAll('input')].forEach((input, k) => setNum(input, v?.[k] ?? 0));
  }

  changed() {
    this.onChange?.();
  }

  syncEnabled() {
    const p = $('payload-on').checked;
    for (const id of ['payload-link', 'payload-mass']) $(id).disabled = !p;
    for (const i of $('payload-com').querySelectorAll('input')) i.disabled = !p;
    const s = $('sensor-on').checked;
    for (const id of ['sensor-link', 'sensor-csv']) $(id).disabled = !s;
    for (const i of document.querySelectorAll('#sensor-point input, #sensor-axis input')) i.disabled = !s;
  }

  // A new model: the joints table, start/goal rows, link choices.
  setModel(model) {
    this.model = model;
    const tbody = $('joint-table').querySelector('tbody');
    tbody.replaceChildren();
    this.poseInputs = [];
    model.joints.forEach((j, idx) => {
      const r = jointRange(j);
      const tr = document.createElement('tr');
      const lim = r.limited ? `${fmt(r.min, 3)} … ${fmt(r.max, 3)}` : 'unlimited';
      const vmax = Number.isFinite(j.limits?.velocity) ? `|v| ≤ ${fmt(j.limits.velocity, 3)}` : '';
      tr.innerHTML = `<td class="jname" title="${escapeHtml(j.name)} moves ${escapeHtml(j.link)}">${escapeHtml(j.name)}</td>
        <td class="jtype" title="${j.type}">${j.type === 'prismatic' ? 'P' : 'R'}</td>
        <td class="jlim" title="${lim} ${r.unit}; ${escapeHtml(vmax)} ${r.unit}/s">${lim}<span class="muted"> ${r.unit}</span><br><span class="muted">${escapeHtml(vmax)} ${r.unit}/s</span></td>
        <td class="jpose"><input type="range" step="0.001"><output></output></td>`;
      const slider = tr.querySelector('input');
      slider.min = String(r.min);
      slider.max = String(r.max);
      slider.value = '0';
      slider.dataset.joint = j.name;
      slider.setAttribute('aria-label', `pose ${j.name}`);
      const out = tr.querySelector('output');
      out.textContent = '0.000';
      slider.addEventListener('input', () => {
        delete slider.dataset.exact; // dragged: the slider's own value
        out.textContent = Number(slider.value).toFixed(3);
        const q = this.poseInputs.map((s) => Number(s.value));
        this.showMimicPose(q);
        this.onPose?.(q);
      });
      this.poseInputs.push(slider);
      tbody.append(tr);
    });
    // Mimic joints: no coordinate of their own; each row shows multiplier · q[leader] + offset.
    const coordinateOf = new Map(model.joints.map((j, c) => [j.name, c]));
    this.mimicOutputs = (model.mimic ?? []).map((m) => {
      const r = jointRange(m);
      const tr = document.createElement('tr');
      tr.className = 'mimic';
      const lim = r.limited ? `${fmt(r.min, 3)} … ${fmt(r.max, 3)}` : 'unlimited';
      const rule = `${fmt(m.multiplier, 4)} · ${m.leader}${m.offset ? ` ${m.offset < 0 ? '-' : '+'} ${fmt(Math.abs(m.offset), 4)}` : ''}`;
      tr.innerHTML = `<td class="jname" title="${escapeHtml(m.name)} moves ${escapeHtml(m.link)}: mimic joint, ${escapeHtml(rule)}">${escapeHtml(m.name)}</td>
        <td class="jtype" title="${m.type}, mimic">${m.type === 'prismatic' ? 'P' : 'R'}</td>
        <td class="jlim" title="${lim} ${r.unit}">${lim}<span class="muted"> ${r.unit}</span></td>
        <td class="jpose" title="= ${escapeHtml(rule)}"><span class="muted jrule">mimic</span><output></output></td>`;
      tbody.append(tr);
      return { output: tr.querySelector('output'), coordinate: coordinateOf.get(m.leader), multiplier: m.multiplier, offset: m.offset };
    });
    this.showMimicPose(model.joints.map(() => 0));

    // start and goal of a polynomial move: slider and number per joint
    const sg = $('startgoal');
    sg.replaceChildren();
    const head = document.createElement('div');
    head.className = 'sg-row sg-head';
    head.innerHTML = '<span></span><span>start</span><span>goal</span>';
    sg.append(head);
    this.startInputs = [];
    this.goalInputs = [];
    model.joints.forEach((j, idx) => {
      const r = jointRange(j);
      const row = document.createElement('div');
      row.className = 'sg-row';
      row.append(jointNameCell(j.name, 'span', `${j.name} [${r.unit}]`));
      for (const which of ['start', 'goal']) {
        const cell = document.createElement('span');
        cell.className = 'sg-cell';
        const slider = document.createElement('input');
        slider.type = 'range';
        slider.min = String(r.min);
        slider.max = String(r.max);
        slider.step = '0.001';
        slider.value = '0';
        slider.setAttribute('aria-label', `${which} ${j.name} slider`);
        const number = document.createElement('input');
        number.type = 'number';
        number.step = '0.01';
        number.min = String(r.min);
        number.max = String(r.max);
        number.value = '0';
        number.dataset.field = `/trajectory/${which}/${idx}`;
        number.dataset.errorHost = `/trajectory/${which}`;
        number.setAttribute('aria-label', `${which} ${j.name} [${r.unit}]`);
        slider.addEventListener('input', () => {
          setNum(number, round(Number(slider.value), 3));
          this.changed();
        });
        number.addEventListener('input', () => {
          if (number.value !== '') slider.value = number.value;
          this.changed();
        });
        cell.append(slider, number);
        row.append(cell);
        (which === 'start' ? this.startInputs : this.goalInputs).push(number);
      }
      sg.append(row);
    });

    const links = model.links.map((l) => l.name);
    const moving = model.links.filter((l) => l.moved_by).map((l) => l.name);
    for (const id of ['payload-link', 'sensor-link']) {
      $(id).replaceChildren(...moving.map((n) => new Option(n, n)));
      $(id).value = moving[moving.length - 1] ?? links[0];
    }
    this.waypoints = null;
    this.renderWaypoints();
    this.sim = null;
    this.renderSim();
  }

  setPose(q) {
    (this.poseInputs ?? []).forEach((s, j) => {
      if (q[j] == null) return;
      s.value = String(q[j]);
      s.dataset.exact = String(q[j]); // the slider snaps to its steps; the pose is kept as given
      s.nextElementSibling.textContent = Number(q[j]).toFixed(3);
    });
    this.showMimicPose(q);
  }

  showMimicPose(q) {
    for (const m of this.mimicOutputs ?? []) {
      const leader = q[m.coordinate];
      if (leader != null) m.output.textContent = (m.multiplier * leader + m.offset).toFixed(3);
    }
  }

  // --- waypoints ---------------------------------------------------------------------------

  renderWaypoints() {
    const table = $('waypoints');
    table.replaceChildren();
    if (!this.model) return;
    const head = document.createElement('tr');
    head.innerHTML = `<th>t [s]</th>${this.model.joints.map((j) => `<th title="${escapeHtml(j.name)}">${escapeHtml(j.name)}</th>`).join('')}`;
    table.append(head);
    const wp = this.waypoints ?? { times: [], positions: [] };
    wp.times.forEach((t, i) => {
      const tr = document.createElement('tr');
      const cells = [t, ...this.model.joints.map((_, j) => wp.positions[i]?.[j] ?? 0)];
      cells.forEach((v, c) => {
        const td = document.createElement('td');
        const input = document.createElement('input');
        input.type = 'number';
        input.step = c === 0 ? '0.01' : '0.01';
        setNum(input, v);
        input.dataset.field = c === 0 ? `/trajectory/times/${i}` : `/trajectory/positions/${i}/${c - 1}`;
        input.dataset.errorHost = c === 0 ? '/trajectory/times' : '/trajectory/positions';
        input.setAttribute('aria-label', c === 0 ? `waypoint ${i + 1} time` : `waypoint ${i + 1} ${this.model.joints[c - 1].name}`);
        input.addEventListener('input', () => {
          const x = num(input);
          if (c === 0) this.waypoints.times[i] = x;
          else this.waypoints.positions[i][c - 1] = x;
          this.changed();
        });
        td.append(input);
        tr.append(td);
      });
      table.append(tr);
    });
  }

  defaultWaypoints() {
    const T = num($('traj-duration')) || 1;
    const s = this.startInputs.map(num), g = this.goalInputs.map(num);
    return {
      times: [0, round(T / 2, 4), T],
      positions: [s, s.map((v, j) => round((v + g[j]) / 2, 4)), g],
    };
  }

  addWaypoint() {
    if (!this.waypoints) this.waypoints = this.defaultWaypoints();
    const n = this.waypoints.times.length;
    const last = this.waypoints.times[n - 1] ?? 0;
    const prev = this.waypoints.times[n - 2] ?? last - 0.5;
    this.waypoints.times.push(round(last + Math.max(0.1, last - prev), 4));
    this.waypoints.positions.push((this.waypoints.positions[n - 1] ?? this.model.joints.map(() => 0)).slice());
    this.renderWaypoints();
    this.changed();
  }

  removeWaypoint() {
    if (!this.waypoints || this.waypoints.times.length <= 2) return;
    this.waypoints.times.pop();
    this.waypoints.positions.pop();
    this.renderWaypoints();
    this.changed();
  }

  onTypeChange() {
    const type = $('traj-type').value;
    if (type === 'waypoints' && !this.waypoints) this.waypoints = this.defaultWaypoints();
    if (type === 'simulation') this.ensureSim();
    this.syncType();
    this.renderWaypoints();
    this.renderSim();
    this.changed();
  }

  syncType() {
    const type = $('traj-type').value;
    const other = !['polynomial', 'waypoints', 'simulation'].includes(type);
    $('poly-editor').hidden = type !== 'polynomial';
    $('waypoint-editor').hidden = type !== 'waypoints';
    $('sim-editor').hidden = type !== 'simulation';
    $('degree-field').hidden = type !== 'polynomial';
    $('duration-field').hidden = type !== 'polynomial';
    $('sim-order-field').hidden = type !== 'simulation';
    $('sim-duration-field').hidden = type !== 'simulation';
    $('other-trajectory').hidden = !other;
  }

  // --- simulation ------------------------------------------------------------------------------
  // this.sim: { order, initial: {q, qd, qdd, qddd} (per joint), laws: {1|2|3: [row per joint]},
  // tables: {1|2|3: a tabulated law ({times, values}) loaded from a request, sent as it is} }.
  // Each order keeps its own law (a torque is not a torque rate); the initial state is shared.

  // q from the pose sliders: the pose they were given (the timeline's), or where they were
  // dragged to (within each joint's range).
  poseQ() {
    return (this.poseInputs ?? []).map((s) => {
      const exact = Number(s.dataset.exact);
      if (s.dataset.exact != null && Number.isFinite(exact)) return exact;
      return Math.min(Number(s.max), Math.max(Number(s.min), round(Number(s.value), 3)));
    });
  }

  defaultSim() {
    const zeros = () => this.model.joints.map(() => 0);
    const laws = () => this.model.joints.map(defaultLawRow);
    return { order: 1, initial: { q: this.poseQ(), qd: zeros(), qdd: zeros(), qddd: zeros() }, laws: { 1: laws(), 2: laws(), 3: laws() }, tables: {} };
  }

  ensureSim() {
    if (!this.sim) this.sim = this.defaultSim();
    return this.sim;
  }

  simFromRequest(tr) {
    const sim = this.defaultSim();
    const n = this.model.joints.length;
    sim.order = [1, 2, 3].includes(tr.order) ? tr.order : 1;
    for (const k of STATE_KEYS) {
      const v = tr.initial?.[k];
      if (Array.isArray(v)) sim.initial[k] = this.model.joints.map((_, j) => v[j] ?? 0);
    }
    for (const p of [1, 2, 3]) {
      const law = tr[LAW_KEYS[p]];
      if (!law) continue;
      if (Array.isArray(law.constant)) sim.laws[p] = Array.from({ length: n }, (_, j) => lawRow([law.constant[j] ?? 0]));
      else if (Array.isArray(law.polynomial)) sim.laws[p] = Array.from({ length: n }, (_, j) => lawRow(law.polynomial[j] ?? [0]));
      else sim.tables[p] = clone(law);
    }
    return sim;
  }

  // The law of order p as the request sends it: all constant -> {constant}, else {polynomial}.
  lawFor(p) {
    const sim = this.ensureSim();
    if (sim.tables[p]) return clone(sim.tables[p]);
    const rows = sim.laws[p];
    if (rows.every((r) => r.kind === 'constant')) return { constant: rows.map((r) => r.value) };
    return { polynomial: rows.map(rowCoefficients) };
  }

  renderSim() {
    const initial = $('sim-initial'), law = $('sim-law');
    initial.replaceChildren();
    law.replaceChildren();
    if (!this.model || !this.sim) return;
    const sim = this.sim;
    const p = sim.order;
    $('sim-order').value = String(p);
    const types = this.model.joints.map((j) => j.type);
    const base = [...new Set(types.map((t) => (t === 'prismatic' ? 'm' : 'rad')))].join('|');

    // initial state: q, q̇ and, from order 2 on, q̈ (and q⃛ at order 3)
    const keys = STATE_KEYS.slice(0, p + 1);
    const head = document.createElement('tr');
    head.innerHTML = `<th>joint</th>${keys.map((k) => `<th title="${k} at t = 0 [${base}${STATE_UNITS[k]}]">${STATE_NAMES[k]} <span class="muted">${base}${STATE_UNITS[k]}</span></th>`).join('')}`;
    initial.append(head);
    this.model.joints.forEach((jt, j) => {
      const tr = document.createElement('tr');
      tr.append(jointNameCell(jt.name));
      for (const k of keys) {
        const td = document.createElement('td');
        const input = document.createElement('input');
        input.type = 'number';
        input.step = k === 'q' ? '0.01' : '0.1';
        setNum(input, sim.initial[k][j]);
        input.dataset.field = `/trajectory/initial/${k}/${j}`;
        input.dataset.errorHost = '/trajectory/initial';
        input.dataset.state = k;
        input.setAttribute('aria-label', `initial ${k} ${jt.name}`);
        input.addEventListener('input', () => {
          sim.initial[k][j] = num(input);
          this.changed();
        });
        td.append(input);
        tr.append(td);
      }
      initial.append(tr);
    });

    // the law of d^(p−1)τ/dt^(p−1), per joint
    const key = LAW_KEYS[p];
    const lawField = $('sim-law-field');
    lawField.dataset.field = `/trajectory/${key}`;
    const unitOf = (t) => `${t === 'prismatic' ? 'N' : 'N·m'}${LAW_UNITS[p]}`;
    const units = [...new Set(types.map(unitOf))].join(' or ');
    $('sim-law-label').innerHTML = `law: ${LAW_NAMES[p]} <span class="muted">[${units}], t in s${p > 1 ? `; ${p === 2 ? 'τ(0)' : 'τ(0), dτ/dt(0)'} follow${p === 2 ? 's' : ''} from the initial state` : ''}</span>`;
    const table = sim.tables[p];
    const note = $('sim-law-table');
    note.hidden = !table;
    note.replaceChildren();
    if (table) {
      note.append(`A tabulated law from the request (${table.times?.length ?? 0} times), sent as it was loaded. `);
      const edit = document.createElement('button');
      edit.type = 'button';
      edit.className = 'link-button';
      edit.textContent = 'edit per joint instead';
      edit.addEventListener('click', () => {
        delete sim.tables[p];
        this.renderSim();
        this.changed();
      });
      note.append(edit);
      return;
    }
    const rows = sim.laws[p];
    const form = rows.every((r) => r.kind === 'constant') ? 'constant' : 'polynomial';
    const pointer = (j, c) => (form === 'constant' ? `/trajectory/${key}/constant/${j}` : `/trajectory/${key}/polynomial/${j}${c == null ? '' : `/${c}`}`);
    // the unit in the head when every joint has it, else on each row
    const perRow = units.includes(' or ');
    const lawHead = document.createElement('tr');
    lawHead.innerHTML = `<th>joint</th><th>law</th><th>value <span class="muted">${perRow ? '' : escapeHtml(units)}</span></th>${perRow ? '<th></th>' : ''}`;
    law.append(lawHead);
    this.model.joints.forEach((jt, j) => {
      const r = rows[j];
      const tr = document.createElement('tr');
      tr.dataset.joint = jt.name;
      const name = jointNameCell(jt.name);
      const kindCell = document.createElement('td');
      const kind = document.createElement('select');
      for (const [value, label, title] of LAW_KINDS) {
        const o = new Option(label, value);
        o.title = title;
        kind.append(o);
      }
      kind.value = r.kind;
      kind.setAttribute('aria-label', `law kind ${jt.name}`);
      kind.addEventListener('change', () => {
        // the values carry over: a constant c is the ramp (c, 0) and the polynomial "c"
        if (kind.value === 'polynomial' && r.kind !== 'polynomial') r.coeffs = (r.kind === 'ramp' ? [r.value, r.slope] : [r.value]).join(', ');
        if (r.kind === 'polynomial' && kind.value !== 'polynomial') {
          const c = parseList(r.coeffs);
          r.value = typeof c[0] === 'number' ? c[0] : 0;
          r.slope = typeof c[1] === 'number' ? c[1] : 0;
        }
        r.kind = kind.value;
        this.renderSim();
        this.changed();
      });
      kindCell.append(kind);
      const values = document.createElement('td');
      values.className = 'law-values';
      const numberInput = (prop, c, label, title) => {
        const input = document.createElement('input');
        input.type = 'number';
        input.step = '0.1';
        setNum(input, r[prop]);
        input.dataset.field = pointer(j, c);
        input.dataset.errorHost = `/trajectory/${key}`;
        input.dataset.law = prop;
        input.title = title;
        input.setAttribute('aria-label', `${label} ${jt.name}`);
        input.addEventListener('input', () => {
          r[prop] = num(input);
          this.changed();
        });
        return input;
      };
      if (r.kind === 'constant') values.append(numberInput('value', form === 'constant' ? null : 0, 'law value', 'the value for the whole duration'));
      else if (r.kind === 'ramp')
        values.append(numberInput('value', 0, 'law value at 0', 'the value at t = 0'), numberInput('slope', 1, 'law slope', 'the slope, per s'));
      else {
        const input = document.createElement('input');
        input.type = 'text';
        input.value = r.coeffs;
        input.placeholder = 'c0, c1, c2 …';
        input.title = 'c0 + c1 t + c2 t² …: the coefficients, comma-separated';
        input.dataset.field = pointer(j);
        input.dataset.errorHost = `/trajectory/${key}`;
        input.dataset.law = 'coeffs';
        input.setAttribute('aria-label', `law coefficients ${jt.name}`);
        input.addEventListener('input', () => {
          r.coeffs = input.value;
          this.changed();
        });
        values.append(input);
      }
      const unit = document.createElement('td');
      unit.className = 'unit muted';
      unit.textContent = unitOf(jt.type);
      tr.append(name, kindCell, values);
      if (perRow) tr.append(unit);
      law.append(tr);
    });
  }

  // --- accelerometer measurement ------------------------------------------------------------

  async loadCsv(file) {
    if (!file) return;
    const text = await file.text();
    this.setMeasured({ csv: text }, file.name);
    this.changed();
  }

  setMeasured(measured, name) {
    this.sensorMeasured = measured;
    const info = $('sensor-csv-info');
    if (!measured) {
      info.textContent = 'none loaded';
      $('sensor-csv').value = '';
    } else {
      const rows = measured.csv != null ? measured.csv.trim().split(/\r?\n/).filter((l) => /^\s*[-+.\d]/.test(l)).length : measured.times?.length ?? 0;
      info.textContent = `${name ?? 'measurement'}: ${rows} samples`;
    }
    $('sensor-csv-clear').hidden = !measured;
  }

  // --- request <-> fields -------------------------------------------------------------------

  setFromRequest(request) {
    this.base = clone(request) ?? {};
    delete this.base.preset;
    // the motion design's options are the Motion design panel's (optimize.js), not the move's
    if (this.base.trajectory && typeof this.base.trajectory === 'object') delete this.base.trajectory.optimize;
    const tr = request.trajectory ?? {};
    const typeSelect = $('traj-type');
    const known = ['polynomial', 'waypoints', 'simulation'];
    for (const o of [...typeSelect.options]) if (!known.includes(o.value)) o.remove();
    const bspline = tr.type === 'bspline';
    if (tr.type && !known.includes(tr.type)) {
      const names = { bspline: 'B-spline', joint_trajectory: 'ROS JointTrajectory', samples: tr.joint_states ? 'JointState samples' : 'measured samples' };
      typeSelect.append(new Option(`${names[tr.type] ?? tr.type} (from the request)`, tr.type));
      $('other-trajectory').textContent = bspline
        ? `This move is a B-spline of degree ${tr.degree} with ${tr.control_points?.length ?? 0} control points over ${tr.knots?.[tr.knots.length - 1] ?? '?'} s (an optimized move): it is sent as it was loaded, since the editor does not edit control points. Optimize refines it further; JSON and Copy link keep it; choose polynomial or waypoints to edit a move from its start and goal again.`
        : tr.type === 'joint_trajectory'
          ? `This move is a ROS trajectory message (${rosPoints(tr)} points, played with ${tr.interpolation ?? 'controller'} interpolation, e.g. from a recording): it is sent as it was loaded; "samples" sets how often it is evaluated. Choose polynomial or waypoints to edit a move instead.`
          : tr.type === 'samples'
            ? `This move is measured (${tr.joint_states ? `${tr.joint_states.length} JointState messages` : `${tr.times?.length ?? '?'} samples`}), fitted by the server's smoothing spline: it is sent as it was loaded; "samples" sets how often the fit is evaluated.`
            : `This request's trajectory is of type "${tr.type}"; it is sent as it was loaded (the editor edits polynomial and waypoint moves and simulations).`;
    }
    typeSelect.value = tr.type ?? 'polynomial';
    if (!bspline) $('traj-degree').value = String(tr.degree ?? 5); // a B-spline's degree is no polynomial's
    const recorded = recordedEnds(tr, this.model.joints.map((j) => j.name));
    const recordedDuration = recorded?.duration > 0 ? recorded.duration : null;
    setNum($('traj-duration'), tr.duration ?? (tr.times ? tr.times[tr.times.length - 1] : bspline && tr.knots?.length ? tr.knots[tr.knots.length - 1] : recordedDuration ?? 1));
    $('traj-samples').value = String(tr.samples ?? 101);
    const n = this.model.joints.length;
    // (a clamped B-spline starts at its first control point and ends at its last)
    const start = tr.start ?? tr.positions?.[0] ?? tr.initial?.q ?? tr.control_points?.[0] ?? recorded?.start ?? new Array(n).fill(0);
    const goal = tr.goal ?? tr.positions?.[tr.positions.length - 1] ?? tr.control_points?.[tr.control_points.length - 1] ?? recorded?.goal ?? start;
    this.startInputs.forEach((input, j) => {
      setNum(input, start[j] ?? 0);
      input.previousElementSibling.value = input.value;
    });
    this.goalInputs.forEach((input, j) => {
      setNum(input, goal[j] ?? 0);
      input.previousElementSibling.value = input.value;
    });
    this.waypoints = tr.type === 'waypoints' ? { times: clone(tr.times) ?? [], positions: clone(tr.positions) ?? [] } : null;
    const simulation = tr.type === 'simulation';
    this.sim = simulation ? this.simFromRequest(tr) : null;
    setNum($('sim-duration'), simulation ? tr.duration ?? 1 : 1);
    $('sim-tolerance').value = simulation && tr.tolerance != null ? String(tr.tolerance) : '';
    this.syncType();
    this.renderWaypoints();
    this.renderSim();

    const p = request.payload;
    $('payload-on').checked = !!p;
    if (p) {
      if (p.link) $('payload-link').value = p.link;
      setNum($('payload-mass'), p.mass ?? 0);
      this.writeVec3($('payload-com'), p.com ?? [0, 0, 0]);
    }
    const s = request.sensor;
    $('sensor-on').checked = !!s;
    if (s) {
      if (s.link) $('sensor-link').value = s.link;
      this.writeVec3($('sensor-point'), s.point ?? [0, 0, 0]);
      this.writeVec3($('sensor-axis'), s.axis ?? [0, 0, 1]);
      $('sensor-section').open = true;
    }
    this.setMeasured(s?.measured ? clone(s.measured) : null, 'measurement (from the request)');
    this.syncEnabled();
  }

  toRequest(modelId) {
    const req = clone(this.base) ?? {};
    delete req.preset;
    delete req.urdf;
    req.model = modelId;
    const type = $('traj-type').value;
    const old = req.trajectory ?? {};
    const samples = num($('traj-samples'));
    if (type === 'polynomial') {
      const keep = old.type === 'polynomial' ? old : {};
      req.trajectory = {
        ...keep,
        type,
        degree: Number($('traj-degree').value),
        duration: num($('traj-duration')),
        start: this.startInputs.map(num),
        goal: this.goalInputs.map(num),
      };
    } else if (type === 'waypoints') {
      const keep = old.type === 'waypoints' ? old : {};
      const wp = this.waypoints ?? this.defaultWaypoints();
      req.trajectory = { ...keep, type, times: wp.times.slice(), positions: wp.positions.map((r) => r.slice()) };
    } else if (type === 'simulation') {
      const keep = old.type === 'simulation' ? clone(old) : {};
      const sim = this.ensureSim();
      const p = sim.order;
      for (const k of Object.values(LAW_KEYS)) delete keep[k];
      const initial = {};
      for (const k of STATE_KEYS.slice(0, p + 1)) initial[k] = sim.initial[k].slice();
      req.trajectory = { ...keep, type, order: p, duration: num($('sim-duration')), initial, [LAW_KEYS[p]]: this.lawFor(p) };
      const tol = $('sim-tolerance').value.trim();
      if (tol === '') delete req.trajectory.tolerance;
      else req.trajectory.tolerance = Number.isFinite(Number(tol)) ? Number(tol) : tol;
    } else {
      req.trajectory = old; // loaded as it is
    }
    if (type !== old.type || !('at' in old)) {
      delete req.trajectory.at;
      if (['polynomial', 'waypoints', 'simulation', 'bspline', 'samples', 'joint_trajectory'].includes(type)) req.trajectory.samples = samples;
    }
    delete req.trajectory.optimize; // added by Optimize only (main.js)

    if ($('payload-on').checked) {
      req.payload = {
        ...(req.payload ?? {}),
        link: $('payload-link').value,
        mass: num($('payload-mass')),
        com: this.readVec3($('payload-com')),
      };
    } else delete req.payload;

    if ($('sensor-on').checked) {
      const sensor = {
        ...(req.sensor ?? {}),
        link: $('sensor-link').value,
        point: this.readVec3($('sensor-point')),
        axis: this.readVec3($('sensor-axis')),
      };
      if (this.sensorMeasured) sensor.measured = this.sensorMeasured;
      else delete sensor.measured;
      req.sensor = sensor;
    } else delete req.sensor;
    return req;
  }

  // The payload and sensor as drawn in the 3D view.
  payload() {
    if (!$('payload-on').checked) return null;
    return { link: $('payload-link').value, mass: num($('payload-mass')) ?? 0, com: this.readVec3($('payload-com')).map((v) => v ?? 0) };
  }

  sensor() {
    if (!$('sensor-on').checked) return null;
    return { link: $('sensor-link').value, point: this.readVec3($('sensor-point')).map((v) => v ?? 0), axis: this.readVec3($('sensor-axis')).map((v) => v ?? 0) };
  }

  // --- errors ---------------------------------------------------------------------------------

  clearErrors() {
    for (const e of document.querySelectorAll('.field-error')) e.textContent = '';
    for (const e of document.querySelectorAll('.invalid')) e.classList.remove('invalid');
    $('request-error').hidden = true;
    $('request-error').textContent = '';
  }

  // Shows an API error next to the field its JSON pointer names (or the nearest enclosing
  // field that has one); otherwise in the banner above the editor.
  showError(error) {
    this.clearErrors();
    const pointer = error.field ?? '';
    // two fields may name one pointer (the durations of a polynomial and of a simulation, the
    // latter's on its input): the one shown, else the first
    const find = (selector) => {
      const all = [...document.querySelectorAll(selector)];
      return all.find((e) => !e.closest('[hidden]')) ?? all[0] ?? null;
    };
    let target = null;
    for (let p = pointer; p; p = p.slice(0, p.lastIndexOf('/'))) {
      target = find(`[data-field="${CSS.escape(p)}"]`);
      if (target) break;
    }
    if (target) {
      const hostPointer = target.dataset.errorHost;
      const host = hostPointer ? find(`.field[data-field="${CSS.escape(hostPointer)}"]`) : target.closest('.field') ?? target;
      const input = target.matches('input, select') ? target : target.querySelector('input, select');
      input?.classList.add('invalid');
      const slot = host?.querySelector(':scope > .field-error');
      if (slot) {
        slot.textContent = error.message;
        slot.dataset.pointer = pointer;
        host.closest('details')?.setAttribute('open', '');
        slot.scrollIntoView?.({ block: 'nearest' });
        return slot;
      }
    }
    const banner = $('request-error');
    banner.textContent = error.message;
    banner.dataset.pointer = pointer;
    banner.hidden = false;
    return banner;
  }
}

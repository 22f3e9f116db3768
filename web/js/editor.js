// The trajectory editor: joints table with pose sliders, start/goal or waypoints, duration,
// degree, payload and accelerometer. It turns its fields into an energy request and back;
// keys it has no field for (gravity, orders, inertia, end derivatives…) are kept from the
// request it was last given.
import { fmt, escapeHtml } from './format.js';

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
        out.textContent = Number(slider.value).toFixed(3);
        this.onPose?.(this.poseInputs.map((s) => Number(s.value)));
      });
      this.poseInputs.push(slider);
      tbody.append(tr);
    });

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
      const name = document.createElement('span');
      name.className = 'jname';
      name.textContent = j.name;
      name.title = `${j.name} [${r.unit}]`;
      row.append(name);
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
  }

  setPose(q) {
    (this.poseInputs ?? []).forEach((s, j) => {
      if (q[j] == null) return;
      s.value = String(q[j]);
      s.nextElementSibling.textContent = Number(q[j]).toFixed(3);
    });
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
    this.syncType();
    this.renderWaypoints();
    this.changed();
  }

  syncType() {
    const type = $('traj-type').value;
    const other = !['polynomial', 'waypoints'].includes(type);
    $('poly-editor').hidden = type !== 'polynomial';
    $('waypoint-editor').hidden = type !== 'waypoints';
    $('degree-field').hidden = type !== 'polynomial';
    $('duration-field').hidden = type !== 'polynomial';
    $('other-trajectory').hidden = !other;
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
    const tr = request.trajectory ?? {};
    const typeSelect = $('traj-type');
    const known = ['polynomial', 'waypoints'];
    for (const o of [...typeSelect.options]) if (!known.includes(o.value)) o.remove();
    if (tr.type && !known.includes(tr.type)) {
      typeSelect.append(new Option(`${tr.type} (from the request)`, tr.type));
      $('other-trajectory').textContent = `This request's trajectory is of type "${tr.type}"; it is sent as it was loaded (the editor edits polynomial and waypoint moves).`;
    }
    typeSelect.value = tr.type ?? 'polynomial';
    $('traj-degree').value = String(tr.degree ?? 5);
    setNum($('traj-duration'), tr.duration ?? (tr.times ? tr.times[tr.times.length - 1] : 1));
    $('traj-samples').value = String(tr.samples ?? 101);
    const n = this.model.joints.length;
    const start = tr.start ?? tr.positions?.[0] ?? new Array(n).fill(0);
    const goal = tr.goal ?? tr.positions?.[tr.positions.length - 1] ?? start;
    this.startInputs.forEach((input, j) => {
      setNum(input, start[j] ?? 0);
      input.previousElementSibling.value = input.value;
    });
    this.goalInputs.forEach((input, j) => {
      setNum(input, goal[j] ?? 0);
      input.previousElementSibling.value = input.value;
    });
    this.waypoints = tr.type === 'waypoints' ? { times: clone(tr.times) ?? [], positions: clone(tr.positions) ?? [] } : null;
    this.syncType();
    this.renderWaypoints();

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
    } else {
      req.trajectory = old; // loaded as it is
    }
    if (type !== old.type || !('at' in old)) {
      delete req.trajectory.at;
      if (type === 'polynomial' || type === 'waypoints') req.trajectory.samples = samples;
    }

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
    let target = null;
    for (let p = pointer; p; p = p.slice(0, p.lastIndexOf('/'))) {
      target = document.querySelector(`[data-field="${CSS.escape(p)}"]`);
      if (target) break;
    }
    if (target) {
      const hostPointer = target.dataset.errorHost;
      const host = hostPointer ? document.querySelector(`.field[data-field="${CSS.escape(hostPointer)}"]`) : target.closest('.field') ?? target;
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

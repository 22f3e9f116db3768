// Appell's front end: wires the editor, the 3D view, the plots, the summary and the one
// timeline together. window.appell is a small hook for the browser tests.
import { api, ApiError } from './api.js';
import { ArmView } from './scene.js';
import { Editor } from './editor.js';
import { Plots } from './plots.js';
import { renderSummary, readSummary } from './summary.js';
import { requestFromHash, hasRequestInHash, mergePatch, hashForRequest, download, resultToCsv } from './export.js';
import { fmt, escapeHtml } from './format.js';
import { plainDocument, encodingOf, samplesOf, hasSeries } from './series.js';
import { valueAt } from './decimate.js';
import { OptimizePanel, objectiveName, unavailableReason } from './optimize.js';
import { RecordingPanel } from './recording.js';

const $ = (id) => document.getElementById(id);
const SCRUB_STEPS = 10000;
const MAX_HASH = 512 * 1024; // the longest request the URL fragment holds (a recording's may be longer)

const state = {
  ready: false,
  busy: false,
  models: [],
  presets: [],
  modelId: null,
  model: null,
  request: null, // the last request sent
  current: null, // { request, result, label }; an optimized one also { optimization, baseline }
  ghost: null, // the previous one, when comparing (after Optimize: the move as it was, role 'baseline')
  error: null,
  time: 0,
  playing: false,
  speed: 0.25,
  manualPose: null, // joint values from the pose sliders, overriding the timeline
  renderAvailable: false,
  lastComputeMs: null,
  dropped: null, // a robot opened from the user's files: { id, model, urdf, files }
};

const view = new ArmView($('viewer'));
const plots = new Plots($('plots'), { onHoverTime: (t) => setTime(t, { pause: true }) });
const editor = new Editor({
  onPose: (q) => {
    state.manualPose = q;
    pause();
    view.pose(q);
    updateLegend();
  },
  onChange: () => {
    $('preset-select').value = '';
    syncMarkers();
  },
});
const optimizer = new OptimizePanel({ onChange: () => ($('preset-select').value = '') });
const recording = new RecordingPanel({
  onAnalyse: (trajectory) => analyseRecording(trajectory),
  otherBytes: () => (state.dropped?.id === state.modelId ? new TextEncoder().encode(JSON.stringify(state.dropped.urdf)).length : 0),
  model: () => state.model,
  matching: (names) => modelsWithJoints(names),
  onUseModel: (id) => useModel(id),
});

// --- describing a request --------------------------------------------------------------------

function describe(request, { short = false } = {}) {
  const t = request?.trajectory ?? {};
  let s;
  if (t.type === 'polynomial') s = short ? `deg ${t.degree} · ${t.duration} s` : `degree ${t.degree} · ${t.duration} s`;
  else if (t.type === 'waypoints') s = `${t.times?.length ?? 0} waypoints · ${t.times?.[t.times.length - 1]} s`;
  else if (t.type === 'simulation') s = short ? `sim. order ${t.order} · ${t.duration} s` : `simulation of order ${t.order} · ${t.duration} s`;
  else if (t.type === 'joint_trajectory') {
    const jt = t.message?.trajectory?.[0]?.joint_trajectory ?? t.message ?? {};
    const p = jt.points ?? [];
    const end = p[p.length - 1]?.time_from_start;
    const T = end ? Number(end.sec ?? 0) + Number(end.nanosec ?? 0) * 1e-9 : 0;
    if (!t.message) s = 'JointTrajectory (YAML)';
    else s = short ? `JT ${p.length} pts · ${fmt(T, 4)} s` : `JointTrajectory · ${p.length} points · ${fmt(T, 4)} s${t.interpolation ? ` · ${t.interpolation}` : ''}`;
  } else if (t.type === 'samples') {
    const n = t.joint_states?.length ?? t.times?.length;
    s = t.joint_states ? `${n} JointStates` : n != null ? `${n} samples` : 'samples';
  } else if (t.type === 'bspline') s = short ? `B-spline deg ${t.degree} · ${t.knots?.[t.knots.length - 1]} s` : `B-spline of degree ${t.degree} · ${t.control_points?.length ?? 0} points · ${t.knots?.[t.knots.length - 1]} s`;
  else s = t.type ?? 'trajectory';
  if (t.optimize) {
    const o = t.optimize;
    s = short ? `opt. ${objectiveName(o.objective)} · ${s}` : `optimized for ${objectiveName(o.objective)} dt (${o.knots ?? 4} knots${o.limits ? ', limits' : ''}) · ${s}`;
  }
  if (request?.payload && !short) s += ` · ${fmt(request.payload.mass, 3)} kg`;
  return s;
}

function setStatus(text, kind = '') {
  const el = $('status');
  el.textContent = text;
  el.className = `status ${kind}`;
}

// --- model and presets -----------------------------------------------------------------------

async function loadModel(id) {
  if (state.modelId === id && state.model) return;
  $('viewer-loading').hidden = false;
  $('viewer-loading').textContent = 'loading model…';
  const dropped = state.dropped?.id === id ? state.dropped : null;
  const model = dropped ? dropped.model : await api.model(id);
  state.model = model;
  state.modelId = id;
  $('model-select').value = id;
  editor.setModel(model);
  optimizer.setModel(model);
  await view.setModel(model, dropped?.files ?? []);
  $('viewer-loading').hidden = true;
  $('show-frames').checked = view.showFrames; // shown with the inertia boxes where meshes are missing
  state.manualPose = null;
  recording.showMessage();
  // what the 3D view lacks, until another robot is shown (a Compute's status does not clear it)
  const notes = (dropped?.notes ?? []).slice();
  if (view.missingMeshes.length)
    notes.push(`${view.missingMeshes.length} mesh(es) not drawn, their links shown as inertia boxes: ${view.missingMeshes.join('; ')}`);
  $('viewer-notice').textContent = notes.join(' · ');
  $('viewer-notice').hidden = !notes.length;
  if (view.missingMeshes.length) setStatus(`no file for ${view.missingMeshes.length} mesh(es): drawn as inertia boxes`, 'error');
}

// The request as the server takes it: a dropped robot goes as its URDF text.
function withRobot(request) {
  if (state.dropped?.id !== (request.model ?? state.modelId)) return request;
  const { model, ...rest } = request;
  return { ...rest, urdf: state.dropped.urdf };
}

// A robot from the user's files ([{file, path}]): the first .urdf among them, its meshes from
// the others, the server's document of its text (POST /describe; no file leaves the page but
// the URDF text).
async function openRobot(files) {
  const urdfs = files.filter((f) => /\.urdf$/i.test(f.path));
  const urdfFile = urdfs[0] ?? files.find((f) => /\.xml$/i.test(f.path));
  if (!urdfFile) {
    const xacro = files.find((f) => /\.xacro$/i.test(f.path));
    setStatus(xacro ? `${xacro.path} is xacro, not URDF: expand it first (ros2 run xacro xacro ${xacro.file.name} > robot.urdf) and open that`
                    : 'no .urdf file among the files given', 'error');
    return;
  }
  const notes = urdfs.length > 1 ? [`${urdfs.length} .urdf files given: ${urdfFile.path} opened (not ${urdfs.slice(1).map((f) => f.path).join(', ')})`] : [];
  try {
    const urdf = await urdfFile.file.text();
    await whenIdle(); // the last robot's result first
    const model = await api.describe({ urdf });
    const title = model.name || urdfFile.file.name.replace(/\.[^.]*$/, '');
    const id = `file:${urdfFile.file.name}`;
    model.id = id;
    model.name = `${title} (your file)`;
    state.dropped = { id, model, urdf, files: files.filter((f) => f !== urdfFile), notes };
    state.models = state.models.filter((m) => !m.dropped).concat([{ id, name: model.name, dropped: true }]);
    $('model-select').querySelector('option[data-dropped]')?.remove();
    const option = new Option(model.name, id);
    option.dataset.dropped = '1';
    $('model-select').append(option);
    state.modelId = null; // reload even under the same name
    state.ghost = null;
    state.current = null;
    await loadModel(id);
    showResult();
    editor.setFromRequest(defaultRequest(model));
    $('preset-select').value = '';
    syncMarkers();
    await compute();
  } catch (err) {
    const error = err instanceof ApiError ? { code: err.code, message: err.message, field: err.field } : { message: String(err) };
    setStatus(`cannot open ${urdfFile.path}: ${error.message}`, 'error');
  }
}

// Files of a drop, folders walked (DataTransferItem.webkitGetAsEntry), with their paths.
async function droppedFiles(dataTransfer) {
  const out = [];
  const walk = async (entry, prefix) => {
    if (entry.isFile) {
      const file = await new Promise((resolve, reject) => entry.file(resolve, reject));
      out.push({ file, path: prefix + entry.name });
    } else if (entry.isDirectory) {
      const reader = entry.createReader();
      for (;;) {
        const batch = await new Promise((resolve, reject) => reader.readEntries(resolve, reject));
        if (!batch.length) break;
        for (const child of batch) await walk(child, `${prefix}${entry.name}/`);
      }
    }
  };
  const entries = [...dataTransfer.items].map((item) => item.webkitGetAsEntry?.()).filter(Boolean);
  if (entries.length) for (const entry of entries) await walk(entry, '');
  else for (const file of dataTransfer.files) out.push({ file, path: file.name });
  return out;
}

// --- recordings (recording.js) --------------------------------------------------------------

const isRecording = (f) => /\.mcap$/i.test(f.path ?? f.file?.name ?? '');

async function openRecording(file) {
  setStatus(`reading ${file.name}…`);
  await recording.open(file);
  const info = recording.info();
  if (info.error) setStatus(`cannot use ${file.name}`, 'error');
  else setStatus(`${file.name}: ${info.topics.filter((t) => t.kind).length} motion topic(s)`, 'ok');
}

// Analyse: the editor's request (model, orders, payload, sensor…) with the recording's
// trajectory, computed as any request.
async function analyseRecording(trajectory) {
  await whenIdle();
  const request = editor.toRequest(state.modelId);
  request.trajectory = trajectory;
  editor.setFromRequest(request);
  $('preset-select').value = '';
  syncMarkers();
  await compute();
}

// The models (bundled, or the robot dropped) that have every one of these joints.
const modelDocuments = new Map();
async function modelsWithJoints(names) {
  const out = [];
  for (const m of state.models) {
    let doc = state.dropped?.id === m.id ? state.dropped.model : modelDocuments.get(m.id);
    if (!doc) {
      doc = await api.model(m.id);
      modelDocuments.set(m.id, doc);
    }
    const joints = new Set([...doc.joints, ...(doc.mimic ?? [])].map((j) => j.name));
    if (names.every((n) => joints.has(n))) out.push({ id: m.id, name: m.name });
  }
  return out;
}

// Until the running Compute (or Optimize) has shown its result: what changes the robot or the
// request waits for it, so that its answer is not shown as the next one's.
async function whenIdle() {
  while (state.busy || !state.ready) await new Promise((resolve) => setTimeout(resolve, 20));
}

// Changes of the robot or the request (a model, a preset or a link chosen) one after the other,
// each once the Compute before it is in: two chosen during one Compute would otherwise resume
// together, and the second's answer be dropped for the first's.
let changes = Promise.resolve();
function oneAtATime(change) {
  const run = changes.then(whenIdle).then(change);
  changes = run.catch(() => {});
  return run;
}

// Loads a model and starts over with its default request; false (and the reason shown) if it cannot.
async function switchModel(id) {
  try {
    await loadModel(id);
    state.ghost = null;
    state.current = null;
    showResult();
    editor.setFromRequest(defaultRequest(state.model));
    $('preset-select').value = '';
    syncMarkers();
    return true;
  } catch (err) {
    setStatus(`cannot load the model: ${err.message}`, 'error');
    return false;
  }
}

// Switch to a model (as the Model select does); the recording's joints are checked again.
async function useModel(id) {
  await whenIdle();
  if (await switchModel(id)) setStatus(`${state.model.name}: press Analyse`, 'ok');
}

// A quarter of each joint's range from 0 (or its nearest limit), in 1 s or, where a joint's speed
// limit needs it, longer: the quintic's peak speed is 15/8 · |goal − start| / duration.
function defaultRequest(model) {
  const start = [], goal = [];
  let duration = 1;
  for (const j of model.joints) {
    const lo = j.limits?.lower ?? -Math.PI, hi = j.limits?.upper ?? Math.PI;
    const s = Math.min(hi, Math.max(lo, 0));
    const g = Number(Math.min(hi, s + 0.25 * (hi - lo)).toFixed(3));
    start.push(s);
    goal.push(g);
    const speed = j.limits?.velocity;
    if (speed > 0) duration = Math.max(duration, Math.ceil((10 * 1.875 * Math.abs(g - s)) / speed) / 10);
  }
  return {
    model: model.id,
    orders: [0, 1, 2, 3],
    trajectory: { type: 'polynomial', degree: 5, duration, start, goal, samples: 201 },
  };
}

async function applyRequest(request) {
  if (request.preset !== undefined) {  // {"preset": id, …}: the preset's request with the other keys over it, as the server reads it
    const { preset: presetId, ...patch } = request;
    const preset = state.presets.find((p) => p.id === presetId);
    if (!preset) throw new ApiError(0, { error: { code: 'unknown_preset', field: '/preset', message: `no preset "${presetId}"` } });
    request = mergePatch(preset.request, patch);
  }
  const id = request.model ?? state.modelId;
  if (!state.models.some((m) => m.id === id)) throw new ApiError(0, { error: { code: 'unknown_model', field: '/model', message: `the 3D view shows bundled models only; "${id}" is not one` } });
  if (id !== state.modelId) {
    state.ghost = null;
    await loadModel(id);
  }
  editor.setFromRequest(request);
  optimizer.setFromRequest(request);
  $('preset-select').value = ''; // a preset's, choosePreset names it again
  syncMarkers();
  return request;
}

async function choosePreset(id) {
  const preset = state.presets.find((p) => p.id === id);
  if (!preset) return;
  await applyRequest(preset.request);
  $('preset-select').value = id;
  $('preset-select').title = preset.description ?? '';
}

function syncMarkers() {
  view.setPayload(editor.payload());
  view.setSensor(editor.sensor());
  updateLegend();
  syncOptimize();
}

// Optimize is there for the moves the server designs (polynomial, waypoints, B-spline); for
// the others its button is disabled and says why, and the panel shows the reason.
function syncOptimize() {
  const reason = optimizer.syncType($('traj-type').value);
  const b = $('optimize');
  b.dataset.unavailable = reason ? 'true' : 'false';
  b.disabled = state.busy || !!reason;
  b.title = reason
    ? `Optimize is not available: ${reason}`
    : 'Optimize (Ctrl+Shift+Enter): the server reshapes the editor\'s move (start, goal and duration kept) to lower the objective chosen under Motion design; the move as it was stays as the ghost';
}

// --- compute -----------------------------------------------------------------------------------

const sameRequest = (a, b) => JSON.stringify(a) === JSON.stringify(b);

// The request without its motion design: the move as the editor has it.
function plainRequest(request) {
  const out = JSON.parse(JSON.stringify(request));
  if (out.trajectory) delete out.trajectory.optimize;
  return out;
}

// A number field the request reads that holds what is no number ("abc", "1e400"): the browser
// gives it no value, so the request would go without it (the server's default) or with null.
// Its pointer (the field's, or its box's) and a message, else null. Fields not read are not
// looked at: hidden or disabled ones, and the Motion design panel's but for an Optimize.
function unreadableNumberField(optimize) {
  const read = (i) => !i.disabled && !i.closest('[hidden]') && (optimize || !i.closest('#optimize-options'));
  const input = [...document.querySelectorAll('input[type=number]')].find((i) => i.validity.badInput && read(i));
  if (!input) return null;
  const field = input.dataset.field ?? input.closest('[data-field]')?.dataset.field ?? '';
  return { code: 'client', field, message: `${field || 'a field'}: expected a number (what is typed there is none)` };
}

// Compute: the editor's request. Optimize ({optimize: true}): the same request with the Motion
// design panel's trajectory.optimize; the response is the optimized move, and the move as it
// was (this request without optimize: the one shown, or computed alongside) becomes the ghost
// when comparing. {ghost}: the ghost to keep instead of the previous result.
async function compute({ optimize = false, ghost } = {}) {
  if (state.busy) return;
  // a preset whose move is designed (negrean2015_gentlest), not edited since: Compute designs it
  if (state.presets.find((p) => p.id === $('preset-select').value)?.request?.trajectory?.optimize) optimize = true;
  const unreadable = unreadableNumberField(optimize);
  if (unreadable) {
    editor.showError(unreadable);
    setStatus(`error at ${unreadable.field}`, 'error');
    return;
  }
  const request = editor.toRequest(state.modelId);
  if (optimize) {
    const reason = unavailableReason(request.trajectory?.type);
    if (reason) {
      setStatus(`Optimize is not available: ${reason}`, 'error');
      return;
    }
    request.trajectory.optimize = optimizer.spec();
  }
  state.request = request;
  // The address holds the request, but not for the user's own robot, whose files it cannot
  // carry: then it holds none (the previous robot's request would reopen that robot).
  const hash = state.dropped?.id === state.modelId ? '' : hashForRequest(request);
  history.replaceState(null, '', hash && hash.length <= MAX_HASH ? hash : location.pathname + location.search);
  editor.clearErrors();
  setBusy(true, optimize);
  const t0 = performance.now();
  performance.clearMarks('appell:compute');
  performance.mark('appell:compute', { startTime: t0 });
  try {
    const compare = $('compare').checked;
    let baseline = null;
    let result;
    if (optimize) {
      const plain = plainRequest(request);
      const known = [state.current, state.current?.baseline, state.ghost].find((e) => e && !e.optimization && sameRequest(e.request, plain));
      const [optimized, base] = await Promise.all([
        api.energy(withRobot(request)),
        known || !compare ? known ?? null : api.energy(withRobot(plain)).then((r) => ({ request: plain, result: r, label: describe(plain), short: describe(plain, { short: true }) })),
      ]);
      result = optimized;
      baseline = base;
    } else {
      result = await api.energy(withRobot(request));
    }
    state.lastComputeMs = performance.now() - t0;
    if (!compare) state.ghost = null;
    else if (baseline) state.ghost = { ...baseline, role: 'baseline' };
    else if (ghost !== undefined) state.ghost = ghost;
    else if (state.current && state.current.request.model === request.model) state.ghost = { ...state.current, role: 'previous' };
    state.current = { request, result, label: describe(request), short: describe(request, { short: true }) };
    if (result.optimization) {
      state.current.optimization = result.optimization;
      state.current.baseline = baseline ?? (state.ghost?.role === 'baseline' ? state.ghost : null);
    }
    state.error = null;
    document.body.classList.remove('stale');
    showResult();
    markPlotsShown(t0, encodingOf(result));
    const o = result.optimization;
    if (o) setStatus(`✓ ${objectiveName(o.objective)} ${o.reduction_percent >= 0 ? '−' : '+'}${fmt(Math.abs(o.reduction_percent), 3)} % · ${String(o.status).replace(/_/g, ' ')}`, o.status === 'converged' ? 'ok' : '');
    else setStatus(`✓ ${result.time.length} sample${result.time.length === 1 ? '' : 's'}`, 'ok');
    $('status').title = `computed in ${Math.round(state.lastComputeMs)} ms (${encodingOf(result).toUpperCase()})`;
  } catch (err) {
    const error = err instanceof ApiError ? { code: err.code, message: err.message, field: err.field } : { code: 'client', message: String(err), field: '' };
    if (err instanceof ApiError && err.optimization) error.optimization = err.optimization;
    state.error = error;
    editor.showError(error);
    // what is still shown is the last request that computed, not this one: dimmed, and said
    document.body.classList.toggle('stale', !!state.current);
    if (error.optimization) {
      const types = Object.fromEntries((state.model?.joints ?? []).map((j) => [j.name, j.type]));
      optimizer.showInfeasible(error.optimization, types);
    }
    if (/^\/trajectory\/optimize\/limits\/generalized_force/.test(error.field ?? '')) $('opt-torque-limits').open = true;
    setStatus(`${error.field ? `error at ${error.field}` : 'error'}${state.current ? ' · the plots show the last move that computed' : ''}`, 'error');
  } finally {
    setBusy(false);
  }
}

// Performance marks (DevTools' Performance panel shows them): "appell:compute" when Compute
// sends its request; "appell:plots-drawn" at the first task after showResult(), when uPlot has
// drawn every chart (it draws in microtasks), the measure "appell:compute-to-plots" between
// the two; "appell:plots-painted" after the next frame has been painted, the measure
// "appell:compute-to-paint". window.appell.timing() gives the last Compute's durations
// (scripts/bench_browser.mjs reads them).
const timing = { count: 0, responseMs: null, plotsMs: null, paintMs: null, encoding: null };
const afterTask = (fn) => {
  const channel = new MessageChannel();
  channel.port1.onmessage = () => {
    channel.port1.close();
    fn();
  };
  channel.port2.postMessage(null);
};
function markSince(t0, name, measure) {
  performance.clearMarks(name);
  performance.clearMeasures(measure);
  const end = performance.mark(name).startTime;
  performance.measure(measure, { start: t0, end });
  return end - t0;
}
function markPlotsShown(t0, encoding) {
  const responseMs = state.lastComputeMs;
  afterTask(() => {
    const plotsMs = markSince(t0, 'appell:plots-drawn', 'appell:compute-to-plots');
    requestAnimationFrame(() =>
      afterTask(() => {
        const paintMs = markSince(t0, 'appell:plots-painted', 'appell:compute-to-paint');
        Object.assign(timing, { count: timing.count + 1, responseMs, plotsMs, paintMs, encoding });
      }),
    );
  });
}

// What a Compute shows while it runs (the buttons disabled, "Computing…", the spinner, the
// plots dimmed, the status) appears only once it has taken BUSY_VISUALS_MS: a quick one goes
// straight to its result, without flashing them, and without the frames they cost (composited
// in software in headless Chromium, some 30 ms of a core each, which slows the answer's
// download). state.busy, which keeps a second Compute out, is set at once.
const BUSY_VISUALS_MS = 300;
let busyTimer = null;
let busyShown = false;
function setBusy(on, optimizing = false) {
  state.busy = on;
  $('plots').setAttribute('aria-busy', String(on));
  clearTimeout(busyTimer);
  if (on) busyTimer = setTimeout(() => showBusy(true, optimizing), BUSY_VISUALS_MS);
  else if (busyShown) showBusy(false);
  // (an edit while it ran disabled Optimize: syncOptimize reads state.busy)
  else $('optimize').disabled = $('optimize').dataset.unavailable === 'true';
}

function showBusy(on, optimizing = false) {
  busyShown = on;
  for (const [id, label, busyLabel] of [['compute', 'Compute', 'Computing…'], ['optimize', 'Optimize', 'Optimizing…']]) {
    const b = $(id);
    b.disabled = on || (id === 'optimize' && b.dataset.unavailable === 'true');
    const mine = on && (id === 'optimize') === optimizing;
    b.classList.toggle('busy', mine);
    b.querySelector('.label').textContent = mine ? busyLabel : label;
  }
  document.body.classList.toggle('busy', on);
  if (on) setStatus(optimizing ? 'optimizing…' : 'computing…');
}

function ghostLabel(ghost) {
  if (!ghost) return '';
  return ghost.role === 'baseline' ? `as it was: ${ghost.label}` : ghost.label;
}

function showResult() {
  const cur = state.current;
  const result = cur?.result;
  plots.render(result, state.ghost && { result: state.ghost.result, label: `${state.ghost.role === 'baseline' ? 'not opt.' : 'prev.'} ${state.ghost.short}` }, cur?.short);
  renderSummary($('summary'), result, state.ghost, { current: cur?.label, ghost: ghostLabel(state.ghost) });
  $('clear-ghost').disabled = !state.ghost;
  $('export-csv').disabled = !result;
  $('export-json').disabled = !result;
  $('export-joint-trajectory').disabled = !result;
  $('export-png').disabled = !result;
  view.setPath(hasSeries(result, 'q') ? samplesOf(result, 'q') : null);
  // the first result of a model frames the camera on the whole move
  if (result && state.framed !== state.modelId) {
    view.resetView();
    state.framed = state.modelId;
  }
  const t0 = result?.time[0] ?? 0, t1 = result?.time[result.time.length - 1] ?? 0;
  $('time-end').textContent = t1.toFixed(3);
  state.manualPose = null;
  setTime(Math.min(Math.max(state.time, t0), t1));
}

// --- the timeline ----------------------------------------------------------------------------

function span() {
  const t = state.current?.result?.time;
  return t?.length ? [t[0], t[t.length - 1]] : [0, 0];
}

// q at time t, linear between samples (a plain Array: a sample of q may be a Float64Array view).
function qAt(t) {
  const r = state.current?.result;
  if (!r) return null;
  const ts = r.time;
  const q = samplesOf(r, 'q');
  if (t <= ts[0]) return Array.from(q.at(0));
  if (t >= ts[ts.length - 1]) return Array.from(q.at(ts.length - 1));
  let lo = 0, hi = ts.length - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (ts[mid] <= t) lo = mid;
    else hi = mid;
  }
  const a = (t - ts[lo]) / (ts[hi] - ts[lo] || 1);
  const next = q.at(hi);
  return Array.from(q.at(lo), (v, j) => v + a * (next[j] - v));
}

function setTime(t, { pause: doPause = false, fromScrub = false } = {}) {
  const [t0, t1] = span();
  t = Math.min(Math.max(t, t0), t1);
  state.time = t;
  if (doPause) pause();
  state.manualPose = null;
  const q = qAt(t);
  if (q) {
    view.pose(q);
    editor.setPose(q);
  }
  if (!fromScrub) $('scrub').value = String(t1 > t0 ? Math.round(((t - t0) / (t1 - t0)) * SCRUB_STEPS) : 0);
  $('time-now').textContent = t.toFixed(3);
  plots.setCursorTime(t);
  updateLegend();
}

let lastFrame = null;
function frame(now) {
  if (!state.playing) return;
  const [t0, t1] = span();
  if (lastFrame != null) {
    let t = state.time + ((now - lastFrame) / 1000) * state.speed;
    if (t > t1) t = t0 + ((t - t0) % Math.max(t1 - t0, 1e-9));
    setTime(t);
  }
  lastFrame = now;
  requestAnimationFrame(frame);
}

function play() {
  if (!state.current || state.playing) return;
  const [t0, t1] = span();
  if (state.time >= t1) setTime(t0);
  state.playing = true;
  lastFrame = null;
  $('play').textContent = '❚❚';
  $('play').setAttribute('aria-label', 'Pause');
  requestAnimationFrame(frame);
}

function pause() {
  state.playing = false;
  $('play').textContent = '▶';
  $('play').setAttribute('aria-label', 'Play');
}

function togglePlay() {
  state.playing ? pause() : play();
}

function updateLegend() {
  const parts = [`<b>${escapeHtml(state.model?.name ?? '')}</b>`];
  if (state.current) parts.push(state.manualPose ? 'pose from the joint sliders' : `t = ${state.time.toFixed(3)} s`);
  const p = editor.payload?.();
  if (p) parts.push(`<span class="dot payload"></span>payload ${fmt(p.mass, 3)} kg on ${escapeHtml(p.link)}`);
  const s = editor.sensor?.();
  if (s) parts.push(`<span class="dot sensor"></span>accelerometer on ${escapeHtml(s.link)}`);
  if (state.current && view.showPath) parts.push('<span class="dot path"></span>tool path');
  $('viewer-legend').innerHTML = parts.join('<br>');
}

// --- exports -----------------------------------------------------------------------------------

function baseName() {
  const r = state.current?.request;
  const t = r?.trajectory ?? {};
  const kind = t.type === 'polynomial' ? `deg${t.degree}-T${t.duration}` : t.type === 'simulation' ? `sim${t.order}-T${t.duration}` : t.type ?? '';
  return `appell-${r?.model ?? 'result'}-${kind}${t.optimize ? `-opt-${t.optimize.objective ?? 'energy_2'}` : ''}`;
}

// --- the optimized move ----------------------------------------------------------------------

// The request of the optimized move: the request sent, its trajectory the optimization's
// B-spline (plain arrays, whatever the encoding of the answer).
function optimizedRequest() {
  const cur = state.current;
  const t = cur?.optimization?.trajectory;
  if (!t) return null;
  const request = plainRequest(cur.request);
  request.trajectory = plainDocument(t);
  return request;
}

// "use as the move": the B-spline becomes the editor's trajectory and is computed; the move
// the optimization started from stays the ghost.
function useOptimized() {
  const request = optimizedRequest();
  if (!request || state.busy) return;
  const baseline = state.current.baseline;
  // (the same model: no await before compute, which marks the page busy at once)
  editor.setFromRequest(request);
  $('preset-select').value = '';
  syncMarkers();
  return compute({ ghost: baseline ? { ...baseline, role: 'baseline' } : undefined });
}

async function copyOptimized() {
  const request = optimizedRequest();
  if (!request) return;
  try {
    await navigator.clipboard.writeText(JSON.stringify(request.trajectory, null, 1));
    setStatus('B-spline JSON copied', 'ok');
  } catch {
    setStatus('the clipboard is not available: download it instead', 'error');
  }
}

function downloadOptimized() {
  const request = optimizedRequest();
  if (!request) return;
  download(`${baseName()}-bspline.json`, new Blob([JSON.stringify(request, null, 1)], { type: 'application/json' }));
}

// The move shown (the optimized one if it was optimized) as a JointTrajectory message: the
// server's "joint_trajectory" output of the same request.
async function exportJointTrajectory() {
  const request = optimizedRequest() ?? plainRequest(state.current.request);
  request.outputs = ['joint_trajectory'];
  try {
    const response = await api.energy(withRobot(request));
    const message = plainDocument(response).joint_trajectory;
    download(`${baseName()}-joint_trajectory.json`, new Blob([JSON.stringify(message, null, 1)], { type: 'application/json' }));
  } catch (err) {
    setStatus(`JointTrajectory: ${err.message}`, 'error');
  }
}

async function exportPng() {
  if (state.dropped?.id === state.modelId) {
    // the server has not the dropped robot's meshes: the picture of this view
    view.renderNow();
    view.renderer.domElement.toBlob((blob) => download(`${baseName()}-t${state.time.toFixed(3)}.png`, blob));
    setStatus('PNG of the 3D view', 'ok');
    return;
  }
  const q = state.manualPose ?? qAt(state.time) ?? new Array(state.model.joints.length).fill(0);
  const v = view.view();
  // the server's renderer uses the same orbit camera (base frame, degrees, metres)
  const body = {
    model: state.modelId,
    q,
    width: 1280,
    height: 960,
    camera: { azimuth: v.azimuth, elevation: v.elevation, distance: v.distance, target: v.target, fov: v.fovy },
    frames_axes: view.showFrames,
  };
  const sensor = editor.sensor();
  if (sensor) body.sensor = { link: sensor.link, point: sensor.point };
  try {
    setStatus('rendering…');
    const blob = await api.render(body);
    download(`${baseName()}-t${state.time.toFixed(3)}.png`, blob);
    setStatus('PNG rendered by the server', 'ok');
  } catch (err) {
    setStatus(`render failed: ${err.message}`, 'error');
  }
}

async function copyLink() {
  if (state.dropped?.id === state.modelId) {
    setStatus('a link cannot carry your files: export JSON instead', 'error');
    return;
  }
  const request = state.request ?? editor.toRequest(state.modelId);
  const hash = hashForRequest(request);
  if (hash.length > MAX_HASH) {
    setStatus('this request is too long for a link: export JSON instead', 'error');
    return;
  }
  history.replaceState(null, '', hash);
  try {
    await navigator.clipboard.writeText(location.href);
    setStatus('link copied', 'ok');
  } catch {
    setStatus('the address bar holds the link', 'ok');
  }
}

// --- wiring ------------------------------------------------------------------------------------

function wire() {
  $('compute').addEventListener('click', () => compute());
  $('optimize').addEventListener('click', () => compute({ optimize: true }));
  $('summary').addEventListener('click', (e) => {
    const action = e.target.closest('[data-action]')?.dataset.action;
    if (action === 'use-optimized') useOptimized();
    else if (action === 'copy-optimized') copyOptimized();
    else if (action === 'download-optimized') downloadOptimized();
  });
  $('open-urdf').addEventListener('click', () => $('urdf-files').click());
  $('open-urdf-folder').addEventListener('click', () => $('urdf-folder').click());
  for (const input of [$('urdf-files'), $('urdf-folder')])
    input.addEventListener('change', async () => {
      const files = [...input.files].map((file) => ({ file, path: file.webkitRelativePath || file.name }));
      input.value = '';
      if (files.length) await openRobot(files);
    });
  $('viewer').addEventListener('dragover', (e) => {
    e.preventDefault();
    $('viewer').classList.add('dropping');
  });
  $('viewer').addEventListener('dragleave', () => $('viewer').classList.remove('dropping'));
  $('viewer').addEventListener('drop', async (e) => {
    e.preventDefault();
    $('viewer').classList.remove('dropping');
    const files = await droppedFiles(e.dataTransfer);
    const mcap = files.find(isRecording);
    if (mcap) await openRecording(mcap.file);
    else await openRobot(files);
  });
  // a recording may be dropped anywhere on the page (a robot: on the 3D view)
  const hasFiles = (e) => [...(e.dataTransfer?.types ?? [])].includes('Files');
  document.addEventListener('dragover', (e) => {
    if (!hasFiles(e) || $('viewer').contains(e.target)) return;
    e.preventDefault();
    document.body.classList.add('dropping-recording');
  });
  document.addEventListener('dragleave', (e) => {
    if (!e.relatedTarget) document.body.classList.remove('dropping-recording');
  });
  document.addEventListener('drop', async (e) => {
    document.body.classList.remove('dropping-recording');
    if ($('viewer').contains(e.target) || !hasFiles(e)) return;
    e.preventDefault();
    const files = await droppedFiles(e.dataTransfer);
    const mcap = files.find(isRecording);
    if (mcap) await openRecording(mcap.file);
    else if (files.length) setStatus('drop a recording (.mcap) anywhere, a robot (URDF, meshes, a folder) on the 3D view', 'error');
  });
  $('open-recording').addEventListener('click', () => $('recording-file').click());
  $('recording-file').addEventListener('change', async () => {
    const file = $('recording-file').files?.[0];
    $('recording-file').value = '';
    if (file) await openRecording(file);
  });
  $('model-select').addEventListener('change', (e) => {
    const id = e.target.value;
    oneAtATime(async () => {
      if (await switchModel(id)) await compute();
    });
  });
  $('preset-select').addEventListener('change', (e) => {
    const id = e.target.value;
    if (id) oneAtATime(() => choosePreset(id));
  });
  $('play').addEventListener('click', () => togglePlay());
  $('scrub').addEventListener('input', (e) => {
    const [t0, t1] = span();
    pause();
    setTime(t0 + (Number(e.target.value) / SCRUB_STEPS) * (t1 - t0), { fromScrub: true });
  });
  $('speed').addEventListener('change', (e) => (state.speed = Number(e.target.value)));
  $('show-frames').addEventListener('change', (e) => view.setShowFrames(e.target.checked));
  $('show-path').addEventListener('change', (e) => {
    view.setShowPath(e.target.checked);
    updateLegend();
  });
  $('reset-view').addEventListener('click', () => view.resetView());
  $('pose-follow').addEventListener('click', () => setTime(state.time));
  $('pose-zero').addEventListener('click', () => {
    const q = new Array(state.model.joints.length).fill(0);
    editor.setPose(q);
    state.manualPose = q;
    pause();
    view.pose(q);
    updateLegend();
  });
  $('compare').addEventListener('change', (e) => {
    if (!e.target.checked) {
      state.ghost = null;
      showResult();
    }
  });
  $('clear-ghost').addEventListener('click', () => {
    state.ghost = null;
    showResult();
  });
  $('share-order').addEventListener('change', (e) => {
    plots.shareOrder = e.target.value;
    plots.renderShare();
  });
  $('share-mode').addEventListener('change', (e) => {
    plots.shareMode = e.target.value;
    plots.renderShare();
  });
  $('export-csv').addEventListener('click', () => download(`${baseName()}.csv`, new Blob([resultToCsv(state.current.result)], { type: 'text/csv' })));
  $('export-json').addEventListener('click', () =>
    download(`${baseName()}.json`, new Blob([JSON.stringify({ request: state.current.request, response: plainDocument(state.current.result) }, null, 1)], { type: 'application/json' })),
  );
  $('export-joint-trajectory').addEventListener('click', () => exportJointTrajectory());
  $('export-png').addEventListener('click', () => exportPng());
  $('copy-link').addEventListener('click', () => copyLink());

  document.addEventListener('keydown', (e) => {
    if ((e.ctrlKey || e.metaKey) && e.key === 'Enter') {
      e.preventDefault();
      compute({ optimize: e.shiftKey && $('optimize').dataset.unavailable !== 'true' });
      return;
    }
    if (e.key !== ' ' && e.code !== 'Space') return;
    const t = e.target;
    const typing = t instanceof HTMLElement && (t.isContentEditable || t.matches('textarea, select, input:not([type=range]):not([type=button])'));
    if (typing) return;
    e.preventDefault();
    togglePlay();
  });
  window.addEventListener('hashchange', () => {
    const request = requestFromHash(location.hash), undecodable = !request && hasRequestInHash(location.hash);
    oneAtATime(async () => {
      if (undecodable) setStatus("the link's request was not opened: it does not decode to a request", 'error');
      if (!request || JSON.stringify(request) === JSON.stringify(state.request)) return;
      try {
        const applied = await applyRequest(request);
        await compute({ optimize: !!applied.trajectory?.optimize });
      } catch (err) {
        setStatus(`the link's request was not opened: ${err.message}`, 'error');
      }
    });
  });
}

async function start() {
  wire();
  try {
    const [models, presets, openapi] = await Promise.all([api.models(), api.presets(), api.openapi().catch(() => null)]);
    state.models = models;
    state.presets = presets;
    state.renderAvailable = !!openapi?.paths?.['/api/v1/render']?.post;
    $('export-png').hidden = !state.renderAvailable;
    $('model-select').replaceChildren(...models.map((m) => new Option(m.name, m.id)));
    for (const m of models) $('model-select').querySelector(`option[value="${CSS.escape(m.id)}"]`).title = m.source ?? '';
    $('preset-select').append(...presets.map((p) => new Option(p.title ?? p.id, p.id)));

    // the link's request, else the first preset (and then why the link's was not opened)
    let opened = requestFromHash(location.hash);
    let linkProblem = hasRequestInHash(location.hash) && !opened ? 'it does not decode to a request' : null;
    if (opened) {
      try {
        opened = await applyRequest(opened);
      } catch (err) {
        linkProblem = err.message;
        opened = null;
      }
    }
    if (!opened && presets.length) {
      await choosePreset(presets[0].id);
    } else if (!opened) {
      await loadModel(models[0].id);
      editor.setFromRequest(defaultRequest(state.model));
    }
    // a link to an optimized move reopens as that optimization
    await compute({ optimize: !!opened?.trajectory?.optimize });
    if (linkProblem) setStatus(`the link's request was not opened (${linkProblem}): ${presets.length ? 'the first preset is shown' : "the first model's default move is shown"}`, 'error');
  } catch (err) {
    setStatus(`cannot start: ${err.message}`, 'error');
    if (err instanceof ApiError && err.field) editor.showError({ message: err.message, field: err.field });
  } finally {
    state.ready = true;
  }
}

// The test hook: values read from the page (the scene, the plots, the DOM), not recomputed.
window.appell = {
  state,
  armJointAngle: (name) => view.jointAngle(name),
  cursorTimes: () => plots.cursorTimes(),
  summary: () => readSummary($('summary')),
  // the summary's optimization report as shown (exact numbers from its data attributes)
  optimization: () => readSummary($('summary')).optimization ?? null,
  optimizedRequest,
  useOptimized,
  // the Recording panel as shown: the file's topics, the one picked, the trajectory last built
  recording: () => recording.info(),
  openRecording,
  // the current (or previous) result as its JSON document, and how it came (cbor or json)
  resultDocument: (which = 'current') => plainDocument(state[which]?.result),
  resultEncoding: (which = 'current') => encodingOf(state[which]?.result),
  // what a chart plots: series `series` (0: time) of its full table (every sample, before the
  // decimation for drawing) at index i
  plotted: (chart, series, i) => {
    const col = plots.charts.find((c) => c.id === chart)?.full[series];
    return col && valueAt(col, i);
  },
  // what a chart draws: its uPlot data (the full table decimated to its width), { x, y }, the
  // time range shown, { min, max }, the rows of the data uPlot painted for the series last,
  // idxs [first, last], whether it is shown and the y scale, { ymin, ymax }
  drawn: (chart, series) => {
    const u = plots.charts.find((c) => c.id === chart)?.u;
    return u && { x: Array.from(u.data[0]), y: Array.from(u.data[series], (v) => v ?? null), min: u.scales.x.min, max: u.scales.x.max, idxs: [...u.series[series].idxs], shown: u.series[series].show, ymin: u.scales.y.min, ymax: u.scales.y.max };
  },
  // a chart's legend as shown, and the sample it reads (full table): { index, values, legend }
  readout: (chart) => plots.readout(chart),
  timeShown: () => Number($('time-now').textContent),
  setTime: (t) => setTime(t, { pause: true }),
  pause,
  play,
  setView: (v) => view.setView(v),
  getView: () => view.view(),
  renderNow: () => view.renderNow(),
  missingMeshes: () => view.missingMeshes,
  meshesOf: (link) => {
    let n = 0;
    view.links.get(link)?.traverse((o) => (n += o.isMesh && !o.name.startsWith('inertia:') ? 1 : 0));
    return n;
  },
  toolLink: () => view.kin?.toolLink(),
  verticesOf: (link) => {
    let n = 0;
    view.links.get(link)?.traverse((o) => (n += o.isMesh && !o.name.startsWith('inertia:') ? o.geometry.attributes.position.count : 0));
    return n;
  },
  // the last Compute's durations (ms) from sending its request: to the response read and
  // decoded (responseMs), to every plot drawn (plotsMs), to the next frame painted (paintMs);
  // count: how many Computes were measured
  timing: () => ({ ...timing }),
  idle: whenIdle,
};

start();

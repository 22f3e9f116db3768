// The summary panel: energy peaks with their times and integrals (the previous result's
// peaks beside them), generalized-force peaks per joint, the limit warnings and, for a
// simulation, its integrator's report (steps, error, energy balance, initial forces, limits).
import { fmt, prettyUnit, orderLabel, ORDER_NAMES, escapeHtml, unitFor } from './format.js';

export function renderSummary(host, result, ghost, labels) {
  if (!result) {
    host.innerHTML = '<p class="muted">Compute a trajectory to see its peaks, integrals and warnings.</p>';
    return;
  }
  const s = result.summary ?? {};
  const g = ghost?.result?.summary;
  const orders = Object.keys(s.energy ?? {}).sort((a, b) => a - b);
  // the unit of ∫E dt: the energy's unit times s
  const intUnit = (p) => {
    const u = String(result.units?.energy?.[p] ?? '');
    const m = u.match(/^(.*)\/s\^(\d+)$/);
    if (!m) return prettyUnit(`${u}·s`);
    const k = Number(m[2]) - 1;
    return prettyUnit(k > 1 ? `${m[1]}/s^${k}` : `${m[1]}/s`);
  };
  const cell = (v, attrs = '') => `<td class="num" ${attrs} title="${v ?? ''}">${fmt(v)}</td>`;
  const rows = orders
    .map((p) => {
      const e = s.energy[p];
      const pe = g?.energy?.[p];
      const unit = prettyUnit(result.units?.energy?.[p]);
      return `<tr data-order="${p}">
        <th scope="row"><span class="order-dot o${p}"></span>${orderLabel(p)} <span class="muted">${ORDER_NAMES[p] ?? ''}</span></th>
        ${cell(e.peak, `data-peak="${p}"`)}
        <td class="unit">${unit}</td>
        ${cell(e.peak_time, `data-peak-time="${p}"`)}
        ${cell(e.integral, `data-integral="${p}"`)}
        <td class="unit">${intUnit(p)}</td>
        ${g ? `${cell(pe?.peak, `data-ghost-peak="${p}"`)}${cell(pe?.peak_time, `data-ghost-peak-time="${p}"`)}` : ''}
      </tr>`;
    })
    .join('');
  const energyTable = `<table class="summary-table energy-summary">
    <thead><tr><th>energy</th><th class="num">peak</th><th></th><th class="num">at t [s]</th><th class="num" title="time integral (trapezoid rule)">∫ dt</th><th></th>
    ${g ? `<th class="num ghost-col" title="${escapeHtml(labels?.ghost ?? '')}">prev. peak</th><th class="num ghost-col">at t [s]</th>` : ''}</tr></thead>
    <tbody>${rows}</tbody></table>`;

  const forces = s.generalized_force ?? {};
  const ks = Object.keys(forces).sort();
  const joints = result.joints ?? [];
  const fNames = { 0: 'max |Q|', 1: 'max |dQ/dt|', 2: 'max |d²Q/dt²|' };
  // A peak below 1e-9 of its column's largest is rounding (e.g. a vertical axis under gravity
  // alone): shown as ≈ 0, its value in the tooltip.
  const columnMax = Object.fromEntries(ks.map((k) => [k, Math.max(0, ...(forces[k] ?? []).map((f) => Math.abs(f?.peak ?? 0)))]));
  const forceCell = (k, j) => {
    const f = forces[k]?.[j];
    const rounding = f?.peak != null && Math.abs(f.peak) <= 1e-9 * columnMax[k] && f.peak !== 0;
    const title = `${rounding ? `${f.peak} (rounding) ` : ''}at t = ${f?.peak_time ?? ''} s`;
    return `<td class="num" data-force="${k}/${j}" title="${escapeHtml(title)}">${rounding ? '≈ 0' : fmt(f?.peak, 3)}</td>`;
  };
  const forceTable = ks.length
    ? `<table class="summary-table force-summary">
      <thead><tr><th>joint</th>${ks.map((k) => `<th class="num" title="${escapeHtml(prettyUnit(result.units?.generalized_force?.[k]))}">${fNames[k] ?? k}<br><span class="muted">${escapeHtml(prettyUnit(unitFor(result.units?.generalized_force?.[k], result.joint_types)))}</span></th>`).join('')}</tr></thead>
      <tbody>${joints
        .map(
          (name, j) =>
            `<tr><th scope="row">${escapeHtml(name)}</th>${ks.map((k) => forceCell(k, j)).join('')}</tr>`,
        )
        .join('')}</tbody></table>`
    : '';

  const warnings = result.warnings ?? [];
  const warningList = warnings.length
    ? `<ul class="warnings">${warnings.map((w) => `<li class="warning" data-kind="${escapeHtml(w.kind ?? '')}"><span class="warn-icon" aria-hidden="true">⚠</span> ${escapeHtml(w.message ?? JSON.stringify(w))}</li>`).join('')}</ul>`
    : '<p class="ok">✓ within the position and speed limits</p>';

  const extra = [];
  if (result.tuning) extra.push(`<p class="note">duration tuned: ${escapeHtml(JSON.stringify(result.tuning))}</p>`);
  if (result.fit) extra.push(`<p class="note">fit residual RMS: ${escapeHtml((result.fit.residual_rms ?? []).map((v) => fmt(v, 3)).join(', '))}</p>`);

  host.innerHTML = `
    <div class="summary-head"><h2>Summary</h2><span class="muted">${escapeHtml(labels?.current ?? '')}${g ? ` · <span class="ghost-swatch"></span> ${escapeHtml(labels?.ghost ?? '')}` : ''}</span></div>
    ${energyTable}
    <div class="warn-box">${warningList}${extra.join('')}</div>
    ${simulationReport(result, ghost?.result, labels)}
    ${forceTable}`;
}

// A simulation's report (the response's "simulation"), the previous one's beside it.
function simulationReport(result, ghostResult, labels) {
  const sim = result.simulation;
  if (!sim) return '';
  const g = ghostResult?.simulation;
  const joints = result.joints ?? [];
  const cell = (v, attr, digits = 4) => `<td class="num" ${attr} title="${v ?? ''}">${v == null ? '—' : Number.isInteger(v) ? String(v) : fmt(v, digits)}</td>`;
  const ratio = (s) => (s && s.energy_scale > 0 ? s.energy_balance_residual / s.energy_scale : s?.energy_balance_residual === 0 ? 0 : null);
  const rows = [
    ['steps', 'accepted steps', '', (s) => s.steps],
    ['rejected_steps', 'rejected steps', '', (s) => s.rejected_steps],
    ['worst_error', 'worst step error', 'tolerances', (s) => s.worst_error],
    ['energy_balance_residual', 'energy balance residual', 'J', (s) => s.energy_balance_residual],
    ['energy_scale', 'energy scale', 'J', (s) => s.energy_scale],
    ['energy_balance_relative', 'residual / scale', '', ratio],
  ];
  const titles = {
    worst_error: 'the largest error estimate of an accepted step, in tolerances (≤ 1)',
    energy_balance_residual: 'max |E⁽⁰⁾ + V − E⁽⁰⁾(0) − V(0) − W| over the samples, W the work of the applied forces',
    energy_scale: 'max of |W|, |E⁽⁰⁾|, |V − V(0)| over the samples',
  };
  const reportTable = `<table class="summary-table simulation-summary">
    <thead><tr><th>simulation <span class="muted">order ${escapeHtml(sim.order ?? '')}</span></th><th class="num">value</th><th></th>
    ${g ? `<th class="num ghost-col" title="${escapeHtml(labels?.ghost ?? '')}">prev.</th>` : ''}</tr></thead>
    <tbody>${rows
      .map(
        ([key, name, unit, get]) => `<tr><th scope="row" title="${escapeHtml(titles[key] ?? '')}">${name}</th>${cell(get(sim), `data-sim="${key}"`)}<td class="unit">${unit}</td>${
          g ? cell(get(g), `data-ghost-sim="${key}"`) : ''
        }</tr>`,
      )
      .join('')}</tbody></table>`;

  // τ(0) and dτ/dt(0): what the initial state implies at orders 2 and 3
  const forces = [sim.initial_generalized_force, sim.initial_generalized_force_rate];
  const fUnits = [result.units?.generalized_force?.['0'], result.units?.generalized_force?.['1']];
  const fNames = ['τ(0)', 'dτ/dt(0)'];
  const shown = forces.map((f, k) => (Array.isArray(f) ? k : -1)).filter((k) => k >= 0);
  const forceTable = shown.length
    ? `<table class="summary-table simulation-forces">
      <thead><tr><th title="implied by the initial state">initial</th>${shown.map((k) => `<th class="num">${fNames[k]}<br><span class="muted">${escapeHtml(prettyUnit(unitFor(fUnits[k], result.joint_types)) || '')}</span></th>`).join('')}</tr></thead>
      <tbody>${joints.map((name, j) => `<tr><th scope="row">${escapeHtml(name)}</th>${shown.map((k) => initialCell(forces[k], k, j)).join('')}</tr>`).join('')}</tbody></table>`
    : '';

  // as in the force peaks: below 1e-9 of the column's largest is rounding, shown as ≈ 0
  function initialCell(f, k, j) {
    const v = f[j];
    const big = Math.max(0, ...f.map((x) => Math.abs(x ?? 0)));
    const rounding = v != null && v !== 0 && Math.abs(v) <= 1e-9 * big;
    return `<td class="num" data-sim-force="${k}/${j}" data-value="${v ?? ''}" title="${v ?? ''}${rounding ? ' (rounding)' : ''}">${rounding ? '≈ 0' : fmt(v)}</td>`;
  }

  const events = sim.limit_events ?? [];
  const jointName = (j) => (typeof j === 'number' ? joints[j] ?? `joint ${j}` : String(j ?? ''));
  const eventList = events.length
    ? `<ul class="warnings limit-events">${events
        .map(
          (e) =>
            `<li class="limit-event" data-kind="${escapeHtml(e.kind ?? '')}" data-joint="${escapeHtml(jointName(e.joint))}" data-time="${e.time ?? ''}"><span class="warn-icon" aria-hidden="true">⚠</span> ${escapeHtml(jointName(e.joint))}: ${escapeHtml(String(e.kind ?? '').replace(/_/g, ' '))} ${fmt(e.limit)} reached at t = ${fmt(e.time)} s</li>`,
        )
        .join('')}</ul>`
    : '<p class="ok limit-events">✓ no joint reaches a position or speed limit</p>';
  return `<div class="simulation-report">${reportTable}${eventList}${forceTable}</div>`;
}

// The summary as the page shows it (parsed from the DOM text): for the tests.
export function readSummary(host) {
  const out = { energy: {}, ghost: {}, warnings: [] };
  for (const td of host.querySelectorAll('[data-peak]')) (out.energy[td.dataset.peak] ??= {}).peak = Number(td.textContent);
  for (const td of host.querySelectorAll('[data-peak-time]')) (out.energy[td.dataset.peakTime] ??= {}).peak_time = Number(td.textContent);
  for (const td of host.querySelectorAll('[data-integral]')) (out.energy[td.dataset.integral] ??= {}).integral = Number(td.textContent);
  for (const td of host.querySelectorAll('[data-ghost-peak]')) (out.ghost[td.dataset.ghostPeak] ??= {}).peak = Number(td.textContent);
  for (const td of host.querySelectorAll('[data-ghost-peak-time]')) (out.ghost[td.dataset.ghostPeakTime] ??= {}).peak_time = Number(td.textContent);
  for (const li of host.querySelectorAll('.warning')) out.warnings.push(li.textContent.replace('⚠', '').trim());
  if (host.querySelector('.simulation-report')) {
    out.simulation = {};
    out.ghostSimulation = {};
    for (const td of host.querySelectorAll('[data-sim]')) out.simulation[td.dataset.sim] = Number(td.textContent);
    for (const td of host.querySelectorAll('[data-ghost-sim]')) out.ghostSimulation[td.dataset.ghostSim] = Number(td.textContent);
    out.simulation.initialForce = [];
    for (const td of host.querySelectorAll('[data-sim-force]')) {
      const [k, j] = td.dataset.simForce.split('/').map(Number);
      (out.simulation.initialForce[k] ??= [])[j] = td.textContent.startsWith('≈') ? 0 : Number(td.textContent);
    }
    out.simulation.limitEvents = [...host.querySelectorAll('.limit-event')].map((li) => ({ joint: li.dataset.joint, kind: li.dataset.kind, time: Number(li.dataset.time) }));
  }
  return out;
}

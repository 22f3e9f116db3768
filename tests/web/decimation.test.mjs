// At 10,001 samples the charts draw their series min/max-decimated to their width
// (web/js/decimate.js): every point drawn is a real sample, every series' minimum and maximum
// are drawn exactly, and the legend (the hover readout) shows the sample nearest the cursor
// at full resolution, which need not be a point drawn. A zoom draws the range shown at full
// resolution again (each sample of it). Numbers are compared with the API's JSON answer to the same request.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { liveServerAndBrowser, openPage, idle, postEnergy } from './harness.mjs';

const live = liveServerAndBrowser();

const SAMPLES = 10001;

async function seedPageAt(samples) {
  const presets = await (await fetch(live.server.url + 'api/v1/presets')).json();
  const request = structuredClone(presets.find((p) => p.id === 'negrean2015').request);
  request.trajectory.samples = samples;
  const hash = Buffer.from(JSON.stringify(request)).toString('base64url');
  const opened = await openPage(live.browser.context, `${live.server.url}#request=${hash}`);
  await idle(opened.page);
  return opened;
}

// Each chart's full table (every sample) and what it draws, read from the page.
function charts(page) {
  return page.evaluate(() => {
    const a = window.appell;
    const out = {};
    for (const fig of document.querySelectorAll('figure.chart')) {
      const id = fig.dataset.chart;
      const full = [];
      for (let s = 0; a.plotted(id, s, 0) !== undefined; s++) {
        const col = [];
        for (let i = 0; a.plotted(id, s, i) !== undefined; i++) col.push(a.plotted(id, s, i));
        full.push(col);
      }
      const drawn = full.map((_, s) => a.drawn(id, s).y);
      out[id] = { full, drawn, width: fig.querySelector('canvas').width };
    }
    return out;
  });
}

const col = (rows, j) => rows.map((r) => r[j]);
const finite = (ys) => ys.filter((v) => v != null && Number.isFinite(v));
const min = (ys) => finite(ys).reduce((a, b) => Math.min(a, b));
const max = (ys) => finite(ys).reduce((a, b) => Math.max(a, b));

// The API's series of each chart, in the chart's order (time first); the ghost (the previous
// Compute of the same request) repeats them.
function apiTables(body) {
  const joints = body.joints.map((_, j) => j);
  const tables = {};
  for (const p of Object.keys(body.energy)) tables[`energy-${p}`] = [body.time, body.energy[p], body.energy_highest[p], body.energy[p]];
  for (const k of Object.keys(body.generalized_force)) tables[`force-${k}`] = [body.time, ...joints.map((j) => col(body.generalized_force[k], j))];
  for (const key of ['q', 'qd', 'qdd', 'qddd', 'qdddd']) tables[`motion-${key}`] = [body.time, ...joints.map((j) => col(body[key], j))];
  tables['motion-q'].push(...tables['motion-q'].slice(1));
  // the share chart stacks E(2) link by link: running sums, added as the page adds them
  const links = body.links.map((_, l) => col(body.energy_by_link['2'], l));
  let acc = body.time.map(() => 0);
  tables.share = [body.time, ...links.map((c) => (acc = acc.map((v, i) => v + c[i])))];
  return tables;
}

// The index of the sample nearest time t.
function nearest(time, t) {
  let best = 0;
  for (let i = 1; i < time.length; i++) if (Math.abs(time[i] - t) < Math.abs(time[best] - t)) best = i;
  return best;
}

test('decimated for drawing, every series keeps its exact minimum and maximum, and draws real samples only', async () => {
  const { page, problems } = await seedPageAt(SAMPLES);
  await page.click('#compute'); // the previous result stays as the ghost
  await idle(page);
  const request = await page.evaluate(() => window.appell.state.request);
  const { body } = await postEnergy(live.server, request);
  assert.equal(body.time.length, SAMPLES);
  const index = new Map(body.time.map((t, i) => [t, i]));
  const api = apiTables(body);
  const shown = await charts(page);
  assert.deepEqual(Object.keys(shown).sort(), Object.keys(api).sort());

  for (const [id, chart] of Object.entries(shown)) {
    const expected = api[id];
    assert.equal(chart.full.length, expected.length, `${id}: series`);
    // the chart's table holds every sample: the API's numbers
    for (let s = 0; s < expected.length; s++) assert.deepEqual(chart.full[s], expected[s], `${id}: series ${s}, full table`);
    // drawn: a few points a pixel, not 10,001
    const x = chart.drawn[0];
    assert.ok(x.length > chart.width && x.length <= 4 * chart.width, `${id}: ${x.length} points drawn ${chart.width} px wide`);
    assert.equal(x[0], body.time[0]);
    assert.equal(x[x.length - 1], body.time[SAMPLES - 1]);
    for (let s = 1; s < expected.length; s++) {
      const ys = chart.drawn[s];
      assert.equal(min(ys), min(expected[s]), `${id}: series ${s}, minimum`);
      assert.equal(max(ys), max(expected[s]), `${id}: series ${s}, maximum`);
      // every point drawn is the sample at its time
      for (let n = 0; n < x.length; n++) assert.equal(ys[n], expected[s][index.get(x[n])], `${id}: series ${s}, point ${n} (t = ${x[n]})`);
    }
  }

  // every chart's cursor is at the timeline's time, a chart made anew too (another share order)
  await page.evaluate(() => window.appell.setTime(0.3));
  const t = await page.evaluate(() => window.appell.timeShown());
  await page.selectOption('#share-order', '3');
  for (const [id, at] of Object.entries(await page.evaluate(() => window.appell.cursorTimes()))) assert.ok(Math.abs(at - t) < 2e-3, `the cursor of ${id} at ${at}, the timeline at ${t}`);

  // a wider window: the charts widen and are decimated again to their new width
  const narrow = shown['force-1'];
  await page.setViewportSize({ width: 1600, height: 800 });
  await page.waitForFunction((w) => document.querySelector('figure[data-chart="force-1"] canvas').width > w, narrow.width);
  const wide = (await charts(page))['force-1'];
  assert.ok(wide.drawn[0].length > narrow.drawn[0].length && wide.drawn[0].length <= 4 * wide.width, `${narrow.drawn[0].length} points at ${narrow.width} px, ${wide.drawn[0].length} at ${wide.width} px`);
  for (let s = 1; s < wide.drawn.length; s++) {
    assert.equal(min(wide.drawn[s]), min(api['force-1'][s]), `wider: series ${s}, minimum`);
    assert.equal(max(wide.drawn[s]), max(api['force-1'][s]), `wider: series ${s}, maximum`);
  }
  assert.deepEqual(problems, []);
  await page.close();
});

test('the legend reads the full-resolution sample nearest the cursor, hovered or set by the timeline; a zoom draws every sample of its range', async () => {
  const { page, problems } = await seedPageAt(SAMPLES);
  const request = await page.evaluate(() => window.appell.state.request);
  const { body } = await postEnergy(live.server, request);
  const joints = body.joints.map((_, j) => j);

  // hovering E(2) at 37 % of its width
  const over = await page.locator('figure[data-chart="energy-2"] .u-over').boundingBox();
  const before = await page.evaluate(() => window.appell.timeShown());
  await page.mouse.move(over.x + over.width * 0.37, over.y + over.height / 2);
  await page.waitForFunction((t0) => window.appell.timeShown() !== t0, before);
  const hovered = await page.evaluate(() => ({ r: window.appell.readout('energy-2'), t: window.appell.cursorTimes()['energy-2'] }));
  const k = nearest(body.time, hovered.t);
  assert.equal(hovered.r.index, k);
  assert.deepEqual(hovered.r.values, [body.time[k], body.energy['2'][k], body.energy_highest['2'][k]]);
  assert.equal(hovered.r.legend[0], `${body.time[k].toFixed(3)} s`);
  const e2 = Number(hovered.r.legend[1]);
  assert.ok(Math.abs(e2 - body.energy['2'][k]) <= 5e-4 * Math.abs(body.energy['2'][k]), `legend ${hovered.r.legend[1]}, API ${body.energy['2'][k]}`);

  // the timeline at a sample the force chart does not draw: its legend shows that sample
  const drawn = new Set(await page.evaluate(() => window.appell.drawn('force-0', 0).x));
  const m = body.time.findIndex((t, i) => i > SAMPLES / 2 && !drawn.has(t));
  await page.mouse.move(0, 0);
  await page.evaluate((t) => window.appell.setTime(t), body.time[m]);
  const set = await page.evaluate(() => window.appell.readout('force-0'));
  assert.equal(set.index, m);
  assert.deepEqual(set.values, [body.time[m], ...body.generalized_force['0'][m]]);
  for (const j of joints) {
    const v = body.generalized_force['0'][m][j];
    assert.ok(Math.abs(Number(set.legend[1 + j]) - v) <= 5e-4 * Math.abs(v), `joint ${j}: legend ${set.legend[1 + j]}, API ${v}`);
  }

  // a drag over 4 % of the width zooms every chart: some 400 samples, each one drawn
  const y = over.y + over.height / 2;
  await page.mouse.move(over.x + over.width * 0.4, y);
  await page.mouse.down();
  await page.mouse.move(over.x + over.width * 0.44, y, { steps: 5 });
  await page.mouse.up();
  let range = null;
  for (const id of ['energy-2', 'force-0', 'motion-qdd']) {
    const zoomed = await page.evaluate((id) => window.appell.drawn(id, 2), id);
    range ??= { min: zoomed.min, max: zoomed.max };
    assert.deepEqual({ min: zoomed.min, max: zoomed.max }, range, `${id}: the range shown`);
    const inRange = body.time.flatMap((t, i) => (t >= range.min && t <= range.max ? [i] : []));
    assert.ok(inRange.length > 300 && inRange.length < 600, `${inRange.length} samples in the range shown`);
    const at = new Map(zoomed.x.map((t, n) => [t, n]));
    const expected = id === 'energy-2' ? body.energy_highest['2'] : id === 'force-0' ? col(body.generalized_force['0'], 1) : col(body.qdd, 1);
    for (const i of inRange) assert.equal(zoomed.y[at.get(body.time[i])], expected[i], `${id}: zoomed, sample ${i} drawn`);
  }
  // zoomed over 40 % of the width (some 4,000 samples): decimated over the range shown, its
  // extremes there exact, the lines drawn on to the samples beyond its ends
  await page.mouse.dblclick(over.x + over.width * 0.5, y);
  await page.mouse.move(over.x + over.width * 0.2, y);
  await page.mouse.down();
  await page.mouse.move(over.x + over.width * 0.6, y, { steps: 5 });
  await page.mouse.up();
  const wide = await page.evaluate(() => window.appell.drawn('force-0', 1));
  const inWide = body.time.flatMap((t, i) => (t >= wide.min && t <= wide.max ? [i] : []));
  assert.ok(inWide.length > 3000 && wide.x.length < inWide.length / 2, `${wide.x.length} points drawn for ${inWide.length} samples`);
  const q0 = col(body.generalized_force['0'], 0);
  const ofRange = inWide.map((i) => q0[i]);
  const at = new Map(wide.x.map((t, n) => [t, n]));
  const drawnInRange = wide.y.filter((_, n) => wide.x[n] >= wide.min && wide.x[n] <= wide.max);
  assert.equal(min(drawnInRange), min(ofRange));
  assert.equal(max(drawnInRange), max(ofRange));
  assert.equal(wide.x[0], body.time[inWide[0] - 1]);
  assert.equal(wide.x[wide.x.length - 1], body.time[inWide[inWide.length - 1] + 1]);
  for (const [t, n] of at) assert.equal(wide.y[n], q0[body.time.indexOf(t)], `zoomed: the point at t = ${t}`);

  // double-click: the whole move again, decimated
  await page.mouse.dblclick(over.x + over.width * 0.5, y);
  const whole = await page.evaluate(() => window.appell.drawn('force-0', 1));
  assert.equal(whole.x[0], body.time[0]);
  assert.equal(whole.x[whole.x.length - 1], body.time[SAMPLES - 1]);
  assert.ok(whole.x.length < SAMPLES / 4, `${whole.x.length} points drawn`);
  assert.equal(min(whole.y), min(q0));
  assert.equal(max(whole.y), max(q0));
  assert.deepEqual(problems, []);
  await page.close();
});

// uPlot fires its setScale hook (where a drag's zoom is taken) inside the dragged chart's own
// commit: what the chart paints is read back, the rows of its data it drew and its y range.
test('a drag-zoom paints the chart dragged and the others over the samples of the range shown, their y range from those samples', async () => {
  const { page, problems } = await seedPageAt(SAMPLES);
  const request = await page.evaluate(() => window.appell.state.request);
  const { body } = await postEnergy(live.server, request);
  const api = apiTables(body);
  const over = await page.locator('figure[data-chart="energy-2"] .u-over').boundingBox();
  const y = over.y + over.height / 2;
  const drag = async (from, to) => {
    await page.mouse.move(over.x + over.width * from, y);
    await page.mouse.down();
    await page.mouse.move(over.x + over.width * to, y, { steps: 5 });
    await page.mouse.up();
  };
  // what chart id paints over the range shown: every series from its first sample in the
  // range to its last, a y scale that holds the shown series' samples there and is no more
  // than twice as tall as they span (the page pads and rounds it: plots.js padRange)
  const checkPainted = async (id, label) => {
    const cols = await page.evaluate((id) => {
      let s = 1;
      while (window.appell.plotted(id, s, 0) !== undefined) s++;
      return s - 1;
    }, id);
    let lo = Infinity, hi = -Infinity, range = null;
    for (let s = 1; s <= cols; s++) {
      const d = await page.evaluate(({ id, s }) => window.appell.drawn(id, s), { id, s });
      range ??= { min: d.min, max: d.max };
      const inRange = body.time.flatMap((t, i) => (t >= d.min && t <= d.max ? [i] : []));
      assert.deepEqual(d.idxs, [d.x.indexOf(body.time[inRange[0]]), d.x.indexOf(body.time[inRange[inRange.length - 1]])], `${label}: ${id}, series ${s}: the rows painted (${d.x.length} drawn)`);
      assert.ok(d.idxs[0] >= 0 && d.idxs[1] > d.idxs[0]);
      if (d.shown) for (const i of inRange) (lo = Math.min(lo, api[id][s][i])), (hi = Math.max(hi, api[id][s][i]));
      if (s === cols)
        assert.ok(d.ymin <= lo && d.ymax >= hi && d.ymax - d.ymin <= 2 * (hi - lo), `${label}: ${id}, the y range ${d.ymin} … ${d.ymax} of the samples shown (${lo} … ${hi})`);
    }
    return range;
  };
  const ids = ['energy-2', 'force-0', 'motion-qdd'];
  for (const [from, to] of [[0.4, 0.44], [0.2, 0.6], [0.02, 0.03]]) {
    await drag(from, to);
    const label = `zoomed over ${from}..${to} of the width`;
    const ranges = [];
    for (const id of ids) ranges.push(await checkPainted(id, label));
    for (const r of ranges) assert.deepEqual(r, ranges[0], `${label}: one range shown`);
    assert.ok(ranges[0].min > body.time[0] && ranges[0].max < body.time[SAMPLES - 1], `${label}: ${ranges[0].min} … ${ranges[0].max}`);
    // double-click: the whole move again, painted whole
    await page.mouse.dblclick(over.x + over.width * 0.5, y);
    for (const id of ids) {
      const r = await checkPainted(id, `${label}, then double-clicked`);
      assert.deepEqual(r, { min: body.time[0], max: body.time[SAMPLES - 1] });
    }
  }
  assert.deepEqual(problems, []);
  await page.close();
});

// A joined table (the ghost on other times, a measurement) has no value for a series at the
// other tables' times: each series reads its own sample nearest the cursor.
test('with the ghost on other times (another sample count, then another duration) and a measurement, every series reads its own sample nearest the cursor', async () => {
  const presets = await (await fetch(live.server.url + 'api/v1/presets')).json();
  const request = structuredClone(presets.find((p) => p.id === 'negrean2015').request);
  const times = Array.from({ length: 15 }, (_, k) => 0.0137 + 0.05 * k);
  request.sensor = { link: 'flange', point: [0, 0, 0], axis: [0, 0, 1], measured: { times, values: times.map((t) => 9.81 + Math.sin(7 * t)) } };
  const hash = Buffer.from(JSON.stringify(request)).toString('base64url');
  const { page, problems } = await openPage(live.browser.context, `${live.server.url}#request=${hash}`);
  await idle(page);
  assert.ok(await page.isChecked('#compare'));
  // E(2) on a log axis too (its values ≤ 0 are gaps, null, not a table's holes)
  await page.click('figure[data-chart="energy-2"] .log-toggle');
  for (const [field, value] of [['#traj-samples', '151'], ['#traj-duration', '0.9']]) {
    await page.fill(field, value);
    await page.click('#compute');
    await idle(page);
    const requests = await page.evaluate(() => ({ now: window.appell.state.request, ghost: window.appell.state.ghost?.request }));
    const now = (await postEnergy(live.server, requests.now)).body;
    const ghost = (await postEnergy(live.server, requests.ghost)).body;
    assert.notEqual(now.time.length === ghost.time.length && now.time.every((t, i) => t === ghost.time[i]), true, 'the ghost on other times');
    // each chart's series (after time): [its times, its values]
    const joints = now.joints.map((_, j) => j);
    const expected = { sensor: [[now.time, now.sensor.reading], [now.sensor.measured.time, now.sensor.measured.value], [now.sensor.measured.time, now.sensor.measured.model]] };
    for (const p of Object.keys(now.energy)) expected[`energy-${p}`] = [[now.time, now.energy[p]], [now.time, now.energy_highest[p]], [ghost.time, ghost.energy[p]]];
    expected['energy-2'] = expected['energy-2'].map(([t, v]) => [t, v.map((x) => (x > 0 ? x : null))]);
    expected['motion-q'] = [...joints.map((j) => [now.time, col(now.q, j)]), ...joints.map((j) => [ghost.time, col(ghost.q, j)])];
    const end = now.time[now.time.length - 1];
    for (let n = 0; n < 40; n++) {
      await page.evaluate((t) => window.appell.setTime(t), (end * (n + 0.37)) / 40);
      const read = await page.evaluate((ids) => Object.fromEntries(ids.map((id) => [id, { r: window.appell.readout(id), at: window.appell.cursorTimes()[id] }])), Object.keys(expected));
      for (const [id, series] of Object.entries(expected)) {
        const { r, at } = read[id];
        assert.equal(r.values.length, series.length + 1, id);
        for (const [s, [t, v]] of series.entries()) {
          const want = v[nearest(t, at)];
          const where = `${field} ${value}, ${id}, series ${s + 1} at t = ${at}`;
          assert.equal(r.values[s + 1], want, `${where}: the value read`);
          const shown = r.legend[s + 1];
          if (want == null) assert.equal(shown, '—', where);
          else assert.ok(Math.abs(Number(shown) - want) <= 5e-4 * Math.abs(want), `${where}: legend ${shown}, API ${want}`);
        }
      }
    }
  }
  assert.deepEqual(problems, []);
  await page.close();
});

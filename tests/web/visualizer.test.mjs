// Browser tests of the front end (web/) against the real `appell serve`: the values are read
// from the page (DOM text, the three.js scene, the uPlot cursors), and compared with direct
// API calls.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync, mkdtempSync, cpSync, copyFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { liveServerAndBrowser, openPage, idle, postEnergy, PNG, REPO } from './harness.mjs';

const live = liveServerAndBrowser();

// angles compared modulo 2π (a pose shows an angle only up to full turns)
const angleDiff = (a, b) => Math.abs(Math.atan2(Math.sin(a - b), Math.cos(a - b)));
const rel = (a, b) => Math.abs(a - b) / Math.max(Math.abs(b), 1e-300);
const numberIn = async (page, selector) => Number((await page.locator(selector).textContent()).trim());

// joint j of q at time t, linear between the response's samples (as the page draws it)
function qAt(body, t, j) {
  const ts = body.time;
  let i = ts.findIndex((x) => x > t);
  if (i <= 0) return body.q[i === 0 ? 0 : ts.length - 1][j];
  const a = (t - ts[i - 1]) / (ts[i] - ts[i - 1]);
  return body.q[i - 1][j] + a * (body.q[i][j] - body.q[i - 1][j]);
}

// URDF text dropped on the 3D view as a file of that name, as a user drops one.
async function dropUrdf(page, name, text) {
  await page.evaluate(([name, text]) => {
    const files = new DataTransfer();
    files.items.add(new File([text], name, { type: 'application/xml' }));
    document.querySelector('#viewer').dispatchEvent(new DragEvent('drop', { dataTransfer: files, bubbles: true, cancelable: true }));
  }, [name, text]);
}

async function computeAndWait(page) {
  await page.click('#compute');
  await page.waitForFunction(() => !window.appell.state.busy);
  await idle(page);
}

test('the page loads with no console errors and no failed requests', async () => {
  const { page, problems } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  assert.deepEqual(problems, []);
  const state = await page.evaluate(() => ({
    error: window.appell.state.error,
    model: window.appell.state.modelId,
    charts: document.querySelectorAll('figure.chart canvas').length,
    meshes: document.querySelector('#viewer canvas') != null,
  }));
  assert.equal(state.error, null);
  assert.equal(state.model, 'fanuc_lrmate200ic5h');
  assert.ok(state.charts >= 13, `expected the energy, share, force and motion charts, got ${state.charts}`);
  assert.ok(state.meshes);
  // every chart's axes name a unit
  const labels = (await page.locator('figure.chart').evaluateAll((els) => els.map((e) => JSON.parse(e.dataset.axes)))).flat();
  assert.ok(labels.length >= 26, `axis labels: ${labels.length}`);
  for (const l of labels) assert.match(l, /\[.+\]/, `axis label without a unit: ${l}`);
  await page.close();
});

test("choosing the seed's preset and computing shows the API's E(2) and E(3) peaks", async () => {
  const { page } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  // first its degree-9 sibling, then the seed's move: the degree 9 stays as the ghost
  await page.selectOption('#preset-select', 'negrean2015_degree9');
  await computeAndWait(page);
  await page.selectOption('#preset-select', 'negrean2015');
  assert.equal(await page.inputValue('#traj-degree'), '5');
  assert.equal(await page.inputValue('#traj-duration'), '0.811');
  await computeAndWait(page);

  const api5 = (await postEnergy(live.server, { preset: 'negrean2015' })).body;
  const api9 = (await postEnergy(live.server, { preset: 'negrean2015_degree9' })).body;
  const e2 = await numberIn(page, '#summary [data-peak="2"]');
  const e3 = await numberIn(page, '#summary [data-peak="3"]');
  const t2 = await numberIn(page, '#summary [data-peak-time="2"]');
  // the page shows 4 significant digits
  assert.ok(rel(e2, api5.summary.energy['2'].peak) < 5e-4, `E2 peak on the page ${e2}, API ${api5.summary.energy['2'].peak}`);
  assert.ok(rel(e3, api5.summary.energy['3'].peak) < 5e-4, `E3 peak on the page ${e3}, API ${api5.summary.energy['3'].peak}`);
  assert.ok(rel(t2, api5.summary.energy['2'].peak_time) < 5e-4);
  assert.ok(rel(e2, 1.099e5) < 1e-3, `E2 ≈ 1.099e5, got ${e2}`);
  assert.ok(rel(e3, 2.197e7) < 1e-3, `E3 ≈ 2.197e7, got ${e3}`);
  // the chart captions say the same
  assert.match(await page.locator('figure[data-chart="energy-2"] .chart-peak').textContent(), /peak 1\.099e5 @ 0\.4055 s/);
  assert.match(await page.locator('figure[data-chart="energy-3"] .chart-peak').textContent(), /peak 2\.197e7 @ 0\.4055 s/);
  // compare: the previous (degree 9) peaks beside them
  const g2 = await numberIn(page, '#summary [data-ghost-peak="2"]');
  assert.ok(rel(g2, api9.summary.energy['2'].peak) < 5e-4, `ghost E2 peak ${g2}, API ${api9.summary.energy['2'].peak}`);
  // the warning of the API, shown
  const warnings = await page.locator('#summary .warning').allTextContents();
  assert.equal(warnings.length, api5.warnings.length);
  assert.ok(warnings[0].includes(api5.warnings[0].message));
  // force peaks: joint 3's as the API gives it; joint 1's (a vertical axis, rounding only) as ≈ 0
  const j1 = api5.joints.indexOf('joint_1'), j3 = api5.joints.indexOf('joint_3');
  assert.ok(Math.abs(api5.summary.generalized_force['0'][j1].peak) < 1e-6, 'joint 1 carries no torque in this move');
  assert.equal(await page.locator(`#summary [data-force="0/${j1}"]`).textContent(), '≈ 0');
  assert.ok(rel(await numberIn(page, `#summary [data-force="0/${j3}"]`), api5.summary.generalized_force['0'][j3].peak) < 5e-3);
  // the hook's summary() reads the same DOM
  const s = await page.evaluate(() => window.appell.summary());
  assert.equal(s.energy['2'].peak, e2);
  await page.close();
});

test('scrubbing changes the arm’s joint angle in the scene and moves every plot cursor; hovering a plot poses the arm', async () => {
  const { page } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  const api = (await postEnergy(live.server, { preset: 'negrean2015' })).body;
  const charts = await page.locator('figure.chart').count();
  const j3 = api.joints.indexOf('joint_3');

  await page.evaluate(() => window.appell.setTime(0.05));
  const before = await page.evaluate(() => ({ a: window.appell.armJointAngle('joint_3'), c: window.appell.cursorTimes() }));

  const box = await page.locator('#scrub').boundingBox();
  await page.mouse.click(box.x + box.width * 0.62, box.y + box.height / 2);
  const shown = await numberIn(page, '#time-now');
  const after = await page.evaluate(() => ({ a: window.appell.armJointAngle('joint_3'), c: window.appell.cursorTimes() }));

  assert.ok(shown > 0.3 && shown < 0.7, `time after the scrub: ${shown}`);
  assert.ok(angleDiff(after.a, before.a) > 0.5, `joint_3 in the scene: ${before.a} -> ${after.a}`);
  assert.ok(angleDiff(after.a, qAt(api, shown, j3)) < 5e-3, `joint_3 in the scene ${after.a}, API q at ${shown} s: ${qAt(api, shown, j3)}`);
  assert.equal(Object.keys(after.c).length, charts);
  for (const [id, t] of Object.entries(after.c)) {
    assert.ok(t != null && Math.abs(t - shown) < 2e-3, `cursor of ${id} at ${t}, the timeline at ${shown}`);
    assert.ok(Math.abs(t - before.c[id]) > 0.2, `cursor of ${id} did not move`);
  }

  // hovering the E(2) plot at 25 % of its width moves the timeline, the arm and the cursors
  const over = await page.locator('figure[data-chart="energy-2"] .u-over').boundingBox();
  await page.mouse.move(over.x + over.width * 0.25, over.y + over.height / 2);
  await page.waitForFunction((t0) => Math.abs(Number(document.querySelector('#time-now').textContent) - t0) > 0.05, shown);
  const hovered = await numberIn(page, '#time-now');
  const h = await page.evaluate(() => ({ a: window.appell.armJointAngle('joint_3'), c: window.appell.cursorTimes() }));
  assert.ok(Math.abs(hovered - 0.25 * 0.811) < 0.02, `hovered time ${hovered}`);
  assert.ok(angleDiff(h.a, qAt(api, hovered, j3)) < 5e-3, `joint_3 in the scene ${h.a}, API q at ${hovered} s: ${qAt(api, hovered, j3)}`);
  for (const [id, t] of Object.entries(h.c)) assert.ok(Math.abs(t - hovered) < 2e-3, `cursor of ${id} at ${t}, hovered ${hovered}`);
  await page.close();
});

test('space toggles play, and playing animates the arm', async () => {
  const { page } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  await page.evaluate(() => window.appell.setTime(0));
  await page.locator('#viewer canvas').click({ position: { x: 5, y: 5 } }); // focus outside form fields
  await page.keyboard.press('Space');
  assert.equal(await page.evaluate(() => window.appell.state.playing), true);
  await page.waitForFunction(() => window.appell.state.time > 0.05, null, { timeout: 20000 });
  await page.keyboard.press('Space');
  const paused = await page.evaluate(() => ({ playing: window.appell.state.playing, t: window.appell.state.time, a: window.appell.armJointAngle('joint_3') }));
  assert.equal(paused.playing, false);
  assert.ok(paused.a > 1e-3, `joint_3 after playing: ${paused.a}`);
  await page.waitForTimeout(200);
  assert.equal(await page.evaluate(() => window.appell.state.time), paused.t);
  await page.close();
});

test("a bad value (duration −1) shows the API's message by its field", async () => {
  const { page } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  await page.fill('#traj-duration', '-1');
  await computeAndWait(page);
  const api = await postEnergy(live.server, { preset: 'negrean2015', trajectory: { duration: -1 } });
  assert.equal(api.status, 422);
  assert.equal(api.body.error.field, '/trajectory/duration');
  const slot = page.locator('.field[data-field="/trajectory/duration"] > .field-error');
  assert.equal((await slot.textContent()).trim(), api.body.error.message);
  assert.ok(await slot.isVisible());
  assert.match(await page.getAttribute('#traj-duration', 'class'), /invalid/);
  assert.match(await page.locator('#status').textContent(), /\/trajectory\/duration/);
  // the plots still show the move that computed before: dimmed, and said
  assert.ok(await page.evaluate(() => document.body.classList.contains('stale')));
  assert.match(await page.locator('#status').textContent(), /the plots show the last move that computed/);
  // an element of a waypoint table: the input it names is marked, the message by the table
  await page.selectOption('#traj-type', 'waypoints');
  await page.fill('input[data-field="/trajectory/times/1"]', '0');
  await computeAndWait(page);
  const wpApi = await postEnergy(live.server, await page.evaluate(() => window.appell.state.request));
  assert.equal(wpApi.body.error.field, '/trajectory/times/1');
  assert.equal((await page.locator('.field[data-field="/trajectory/times"] > .field-error').textContent()).trim(), wpApi.body.error.message);
  assert.match(await page.getAttribute('input[data-field="/trajectory/times/1"]', 'class'), /invalid/);
  // the duration's message is gone
  assert.equal((await slot.textContent()).trim(), '');
  // a move that computes again is no longer dimmed
  await page.selectOption('#traj-type', 'polynomial');
  await page.fill('#traj-duration', '1.2');
  await computeAndWait(page);
  assert.equal(await page.evaluate(() => window.appell.state.error), null);
  assert.ok(!(await page.evaluate(() => document.body.classList.contains('stale'))));
  await page.close();
});

// A ROS trajectory (from a recording or a link), then "polynomial": the move goes from the
// message's first positions to its last over its duration (it went from 0 to 0: no move at all).
test('a polynomial chosen after a ROS trajectory starts and ends where the message does', async () => {
  const request = { model: 'fanuc_lrmate200ic5h', trajectory: { type: 'joint_trajectory', samples: 21, message: {
    joint_names: ['joint_3', 'joint_1'],
    points: [{ positions: [0.2, -0.1], time_from_start: { sec: 0, nanosec: 0 } },
      { positions: [0.5, 0.3], time_from_start: { sec: 0, nanosec: 600000000 } },
      { positions: [0.7, 0.4], time_from_start: { sec: 1, nanosec: 500000000 } }] } } };
  const hash = Buffer.from(JSON.stringify(request)).toString('base64url');
  const { page, problems } = await openPage(live.browser.context, `${live.server.url}#request=${hash}`);
  await idle(page);
  assert.equal(await page.evaluate(() => window.appell.state.request.trajectory.type), 'joint_trajectory');
  await page.selectOption('#traj-type', 'polynomial');
  await computeAndWait(page);
  const tr = await page.evaluate(() => window.appell.state.request.trajectory);
  assert.deepEqual([tr.type, tr.start, tr.goal, tr.duration], ['polynomial', [-0.1, 0, 0.2, 0, 0], [0.4, 0, 0.7, 0, 0], 1.5]);
  assert.deepEqual(problems, []);
  await page.close();

  // JointState samples of two publishers (an arm's driver, a wrist's), each naming its own
  // joints: every joint from the first and the last message that names it
  const stamp = (s) => ({ sec: s, nanosec: 0 });
  const states = [];
  for (let k = 0; k <= 10; ++k) {
    states.push({ header: { stamp: stamp(k) }, name: ['joint_1', 'joint_2', 'joint_3'], position: [0.1 * k, 0.2, -0.05 * k] });
    states.push({ header: { stamp: stamp(k) }, name: ['joint_4', 'joint_5'], position: [0.3 + 0.01 * k, -0.2] });
  }
  const logged = { model: 'fanuc_lrmate200ic5h', trajectory: { type: 'samples', joint_states: states, smoothing: 1 } };
  const opened = await openPage(live.browser.context, `${live.server.url}#request=${Buffer.from(JSON.stringify(logged)).toString('base64url')}`);
  await idle(opened.page);
  await opened.page.selectOption('#traj-type', 'polynomial');
  await computeAndWait(opened.page);
  const fromStates = await opened.page.evaluate(() => window.appell.state.request.trajectory);
  assert.deepEqual([fromStates.start, fromStates.goal, fromStates.duration], [[0, 0.2, 0, 0.3, -0.2], [1, 0.2, -0.5, 0.4, -0.2], 10]);
  await opened.page.close();
});

// A pressed chip (a chart's "highest") keeps its white label while the pointer is on it (the
// hover colour was the pressed background's: the label vanished).
test("a pressed chip's label stays readable under the pointer", async () => {
  const { page } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  const chip = page.locator('.highest-toggle').first();
  await chip.click();
  assert.equal(await chip.getAttribute('aria-pressed'), 'true');
  await chip.hover();
  const style = await chip.evaluate((b) => ({ color: getComputedStyle(b).color, background: getComputedStyle(b).backgroundColor }));
  assert.equal(style.color, 'rgb(255, 255, 255)');
  assert.notEqual(style.background, style.color);
  await page.close();
});

// A number field holding what is no number ("1e", as typed on the way to 1e-3): the browser
// gives it no value; the page says so by the field and sends nothing, where the request went
// without it (the server's default, silently) or with null.
test('a number field that holds no number is named, and nothing is sent', async () => {
  const { page } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  const sent = await page.evaluate(() => JSON.stringify(window.appell.state.request));
  await page.locator('#traj-duration').fill('');
  await page.locator('#traj-duration').pressSequentially('1e');
  assert.ok(await page.evaluate(() => document.querySelector('#traj-duration').validity.badInput));
  await page.click('#compute');
  await idle(page);
  const slot = page.locator('.field[data-field="/trajectory/duration"] > .field-error');
  assert.match(await slot.textContent(), /expected a number/);
  assert.equal(await page.evaluate(() => JSON.stringify(window.appell.state.request)), sent);
  await page.close();
});

// Links as users write them by hand: a preset with keys over it is opened as the server reads
// it; one that is no request (a number, text that does not decode) opens the first preset and
// says why, where it failed (or was replaced) without a word and left "loading model…".
test('a link holding a preset, or no request, opens what it can and says why', async () => {
  const link = (request) => `${live.server.url}#request=${Buffer.from(JSON.stringify(request)).toString('base64url')}`;
  let { page } = await openPage(live.browser.context, link({ preset: 'negrean2015', trajectory: { samples: 31 } }));
  await idle(page);
  const api = await postEnergy(live.server, { preset: 'negrean2015', trajectory: { samples: 31 } });
  const shown = await page.evaluate(() => window.appell.resultDocument());
  assert.equal(shown.time.length, 31);
  assert.deepEqual(shown.energy['2'], api.body.energy['2']);
  await page.close();
  for (const bad of [link(42), `${live.server.url}#request=%%%not-base64`]) {
    ({ page } = await openPage(live.browser.context, bad));
    await idle(page);
    assert.match(await page.textContent('#status'), /the link's request was not opened/, bad);
    assert.ok(await page.isHidden('#viewer-loading'), bad);
    assert.equal(await page.evaluate(() => window.appell.state.error), null, bad);
    await page.close();
  }
});

// The y axes' ticks (plots.js linearSplits): at least two inside the range whatever its size,
// in steps of 1, 2, 2.5 or 5 × 10^k (a fast move's E(3) chart, to 4.4e14, showed none).
test('every linear y axis has two ticks or more, in round steps', async () => {
  const { page } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  const cases = await page.evaluate(async () => {
    const { linearSplits } = await import('/js/plots.js');
    const out = [];
    for (const [min, max] of [[0, 4.5e6], [1e13, 4.4e14], [0, 1300], [-3, 5], [-2.2e-7, -1e-8], [0.5, 0.5000001], [0.5, 3.6]])
      for (const height of [50, 80, 130, 400])
        out.push({ min, max, height, ticks: linearSplits({ bbox: { height: height * devicePixelRatio } }, 1, min, max) });
    // a range of a rounding step or so (a joint held at 1 with noise): its ends, not a loop without end
    const held = [[1, 1.0000000000000002], [5e6, 5e6 + 1e-9]].map(([min, max]) => linearSplits({ bbox: { height: 80 } }, 1, min, max));
    return { out, held };
  });
  for (const ticks of cases.held) assert.ok(ticks.length === 2 && ticks[1] > ticks[0], `${ticks}`);
  for (const { min, max, height, ticks } of cases.out) {
    const inside = ticks.filter((v) => v >= min - 1e-9 * (max - min) && v <= max + 1e-9 * (max - min));
    assert.ok(inside.length >= 2, `${min}..${max} at ${height} px: ${ticks}`);
    const step = ticks[1] - ticks[0];
    const mantissa = step / 10 ** Math.floor(Math.log10(step));
    assert.ok([1, 2, 2.5, 5, 10].some((m) => Math.abs(mantissa - m) < 1e-6), `step ${step}`);
    for (let i = 1; i < ticks.length; i++) assert.ok(Math.abs(ticks[i] - ticks[i - 1] - step) <= 1e-6 * Math.abs(step), `${ticks}`);
  }
  await page.close();
});

// A model picked, or a preset, while a Compute runs: the new robot's move is computed once the
// running one is in, and its result shown (the old robot's answer stayed, as the new one's).
test('a model picked while a Compute runs gets its own result', async () => {
  const { page, problems } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  await page.fill('#traj-samples', '100000'); // a Compute that takes longer than loading the next model
  await page.evaluate(() => {
    document.querySelector('#compute').click();
    const select = document.querySelector('#model-select');
    select.value = 'planar_2r';
    select.dispatchEvent(new Event('change'));
  });
  await page.waitForFunction(() => window.appell.state.modelId === 'planar_2r');
  await idle(page);
  const shown = await page.evaluate(() => ({ joints: window.appell.state.current?.result?.joints, model: window.appell.state.current?.request?.model }));
  assert.deepEqual(shown, { joints: ['shoulder', 'elbow'], model: 'planar_2r' });
  assert.deepEqual(problems, []);
  await page.close();
});

// The preset whose move is designed (negrean2015_gentlest), then Compute: the preset's answer,
// the designed move, as the API gives it for the preset.
test('Compute on a preset that designs its move designs it', async () => {
  const { page } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  await page.selectOption('#preset-select', 'negrean2015_gentlest');
  await idle(page);
  await computeAndWait(page);
  const api = await postEnergy(live.server, { preset: 'negrean2015_gentlest' });
  assert.equal(api.status, 200);
  const shown = await page.evaluate(() => window.appell.resultDocument());
  assert.ok(shown.optimization, 'no optimization in the result shown');
  assert.equal(shown.optimization.objective_end, api.body.optimization.objective_end);
  // its duration edited: the preset is left, and Compute computes the move as it is
  await page.fill('#traj-duration', '1.2');
  assert.equal(await page.inputValue('#preset-select'), '');
  await computeAndWait(page);
  assert.equal(await page.evaluate(() => window.appell.resultDocument().optimization), undefined);
  await page.close();
});

test('a copied URL fragment restores the same request', async () => {
  const { page } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  await page.selectOption('#traj-degree', '7');
  await page.fill('#traj-duration', '1.2');
  await page.fill('#payload-mass', '1.5');
  await page.fill('input[data-field="/trajectory/goal/0"]', '0.75');
  await computeAndWait(page);
  const url = page.url();
  assert.match(url, /#request=[A-Za-z0-9_-]+$/);
  const sent = await page.evaluate(() => window.appell.state.request);
  const decoded = JSON.parse(Buffer.from(url.split('#request=')[1], 'base64url').toString('utf8'));
  assert.deepEqual(decoded, sent);
  assert.equal(sent.trajectory.degree, 7);
  assert.equal(sent.trajectory.duration, 1.2);
  assert.equal(sent.trajectory.goal[0], 0.75);
  assert.equal(sent.trajectory.goal[2], Math.PI); // the exact value survives the 4-decimal field
  assert.equal(sent.payload.mass, 1.5);
  const peak = await numberIn(page, '#summary [data-peak="2"]');

  const second = await openPage(live.browser.context, url);
  await idle(second.page);
  const restored = await second.page.evaluate(() => window.appell.state.request);
  assert.deepEqual(restored, sent);
  assert.equal(await second.page.inputValue('#traj-degree'), '7');
  assert.equal(await second.page.inputValue('#traj-duration'), '1.2');
  assert.equal(await second.page.inputValue('#payload-mass'), '1.5');
  assert.equal(await second.page.inputValue('input[data-field="/trajectory/goal/0"]'), '0.75');
  assert.equal(await numberIn(second.page, '#summary [data-peak="2"]'), peak);
  assert.deepEqual(second.problems, []);
  await second.page.close();
  await page.close();
});

test('exports: CSV and JSON of the result; PNG only when the server has a renderer', async () => {
  const { page } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  const [csv] = await Promise.all([page.waitForEvent('download'), page.click('#export-csv')]);
  const text = readFileSync(await csv.path(), 'utf8');
  const lines = text.trim().split('\n');
  assert.equal(lines.length, 202); // header + 201 samples
  assert.match(lines[0], /^"time \[s\]","q_joint_1 \[rad\]"/);
  assert.match(lines[0], /"E2 \[J\/s\^4\]"/);
  assert.match(lines[0], /"Q_joint_3 \[N·m or N\]"/);
  const [json] = await Promise.all([page.waitForEvent('download'), page.click('#export-json')]);
  const doc = JSON.parse(readFileSync(await json.path(), 'utf8'));
  assert.equal(doc.request.model, 'fanuc_lrmate200ic5h');
  assert.equal(doc.response.time.length, 201);
  // The move as a JointTrajectory message: the API's, for a controller.
  const [message] = await Promise.all([page.waitForEvent('download'), page.click('#export-joint-trajectory')]);
  const trajectory = JSON.parse(readFileSync(await message.path(), 'utf8'));
  assert.deepEqual(trajectory.joint_names, ['joint_1', 'joint_2', 'joint_3', 'joint_4', 'joint_5']);
  assert.equal(trajectory.points.length, 201);
  for (const s of [0, 100, 200]) {
    assert.deepEqual(trajectory.points[s].positions, doc.response.q[s]);
    assert.deepEqual(trajectory.points[s].velocities, doc.response.qd[s]);
    assert.deepEqual(trajectory.points[s].accelerations, doc.response.qdd[s]);
    assert.ok(Math.abs(trajectory.points[s].time_from_start.sec + trajectory.points[s].time_from_start.nanosec * 1e-9 - doc.response.time[s]) < 1e-9);
  }

  const openapi = await (await fetch(live.server.url + 'api/v1/openapi.json')).json();
  const hasRender = !!openapi.paths?.['/api/v1/render']?.post;
  assert.equal(await page.locator('#export-png').isVisible(), hasRender);
  if (hasRender) {
    const [png] = await Promise.all([page.waitForEvent('download'), page.click('#export-png')]);
    const bytes = readFileSync(await png.path());
    assert.deepEqual([...bytes.subarray(0, 4)], [0x89, 0x50, 0x4e, 0x47]);
  }
  await page.close();
});

test('a narrow window stacks the panels in one column', async () => {
  const narrow = await live.browser.context.newPage();
  await narrow.setViewportSize({ width: 600, height: 900 });
  await narrow.goto(live.server.url);
  await idle(narrow);
  const layout = await narrow.evaluate(() => {
    const r = (s) => document.querySelector(s).getBoundingClientRect();
    return { view: r('.viewer-panel'), editor: r('#editor'), plots: r('#plots'), scrollWidth: document.documentElement.scrollWidth, innerWidth };
  });
  assert.ok(layout.scrollWidth <= layout.innerWidth + 1, `horizontal overflow: ${layout.scrollWidth} > ${layout.innerWidth}`);
  assert.ok(layout.view.width > 550 && layout.editor.width > 550 && layout.plots.width > 550);
  assert.ok(layout.view.top < layout.editor.top && layout.editor.top < layout.plots.top);
  // a phone's width, and widths just under the three columns' 1130 px: nothing wider than the window
  for (const width of [390, 1101, 1129, 1131]) {
    await narrow.setViewportSize({ width, height: 900 });
    // (the charts follow the panel's width when its ResizeObserver has fired)
    await narrow.waitForFunction((w) => document.documentElement.scrollWidth <= w + 1, width, { timeout: 5000 }).catch(() => {});
    const scrollWidth = await narrow.evaluate(() => document.documentElement.scrollWidth);
    assert.ok(scrollWidth <= width + 1, `at ${width} px the page is ${scrollWidth} px wide`);
  }
  await narrow.close();
});

// A user's robot as they have it (tests/fixtures/demo_robot): a folder with the URDF and its
// meshes (a DAE with its own orange material, an STL), meshes named by package://. The page sends the URDF text only,
// loads the meshes itself, and computes what the API computes for that text.
function writeRobotFolder() {
  const dir = mkdtempSync(path.join(tmpdir(), 'appell-robot-'));
  cpSync(path.join(REPO, 'tests/fixtures/demo_robot'), dir, { recursive: true });
  copyFileSync(path.join(REPO, 'models/fanuc_lrmate200ic5h/meshes/base_link.stl'), path.join(dir, 'demo_description/meshes/base.stl'));
  return { dir, urdf: readFileSync(path.join(dir, 'demo.urdf'), 'utf8') };
}

test('a URDF opened with its mesh folder is drawn in its colours and computes as the API does', async () => {
  const { page, problems } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  const { dir, urdf } = writeRobotFolder();
  await page.setInputFiles('#urdf-folder', dir);
  await page.waitForFunction(() => window.appell.state.model?.name === 'demo (your file)');
  await idle(page);
  const shown = await page.evaluate(() => ({
    error: window.appell.state.error,
    joints: window.appell.state.current?.result?.joints,
    missing: window.appell.missingMeshes(),
    arm: window.appell.meshesOf('arm'),
    base: window.appell.meshesOf('base_link'),
    request: window.appell.state.request,
    energy: window.appell.resultDocument()?.energy, // the JSON document of the page's (CBOR) result
    option: document.querySelector('#model-select').selectedOptions[0].textContent,
  }));
  assert.equal(shown.error, null);
  assert.deepEqual(shown.joints, ['shoulder']);
  assert.deepEqual(shown.missing, []);
  assert.ok(shown.arm >= 1 && shown.base >= 1, `meshes: arm ${shown.arm}, base ${shown.base}`);
  assert.equal(shown.option, 'demo (your file)');
  // the address bar holds no request (the previous robot's would reopen it), and says nothing to reload
  assert.equal(await page.evaluate(() => location.hash), '');
  // the same request with the URDF text, straight to the API
  const { model, ...rest } = shown.request;
  const direct = await postEnergy(live.server, { ...rest, urdf });
  assert.equal(direct.status, 200);
  assert.deepEqual(shown.energy['2'], direct.body.energy['2']);
  // the DAE keeps its orange, the STL takes the URDF's steel blue: both colours are on the canvas
  await page.evaluate(() => window.appell.renderNow());
  const png = PNG.sync.read(await page.locator('#viewer canvas').screenshot());
  let orange = 0, blue = 0;
  for (let i = 0; i < png.data.length; i += 4) {
    const [r, g, b] = [png.data[i], png.data[i + 1], png.data[i + 2]];
    if (r > g + 60 && r > b + 80) orange++;
    if (b > r + 60 && b > g + 30) blue++;
  }
  assert.ok(orange > 500 && blue > 500, `orange ${orange}, blue ${blue} pixels`);
  // its move as a JointTrajectory: the server is sent the URDF text, as for the energies
  const [message] = await Promise.all([page.waitForEvent('download'), page.click('#export-joint-trajectory')]);
  const trajectory = JSON.parse(readFileSync(await message.path(), 'utf8'));
  assert.deepEqual(trajectory.joint_names, ['shoulder']);
  assert.equal(trajectory.points.length, direct.body.time.length);
  assert.deepEqual(trajectory.points.at(-1).positions, direct.body.q.at(-1));
  assert.deepEqual(problems, []);

  // The URDF alone, dropped on the 3D view: no meshes, so inertia boxes and link frames; it still computes.
  await dropUrdf(page, 'dropped.urdf', urdf);
  await page.waitForFunction(() => window.appell.state.dropped?.id === 'file:dropped.urdf' && window.appell.missingMeshes().length === 2);
  await idle(page);
  assert.equal(await page.evaluate(() => window.appell.state.error), null);
  assert.deepEqual(await page.evaluate(() => window.appell.state.current.result.joints), ['shoulder']);
  // what is missing stays said after the Compute, naming the files, and the frames' box is ticked
  assert.ok(await page.isVisible('#viewer-notice'));
  assert.match(await page.textContent('#viewer-notice'), /2 mesh\(es\) not drawn, their links shown as inertia boxes: .*: no such file given/);
  assert.ok(await page.isChecked('#show-frames'));
  // a xacro file alone is named as xacro, with the command that expands it
  await page.setInputFiles('#urdf-files', { name: 'robot.urdf.xacro', mimeType: 'application/xml', buffer: Buffer.from('<robot xmlns:xacro="x"/>') });
  await page.waitForFunction(() => /xacro, not URDF: expand it first \(ros2 run xacro xacro robot\.urdf\.xacro > robot\.urdf\)/.test(document.querySelector('#status').textContent));
  // back on a bundled robot the notice goes
  await page.selectOption('#model-select', 'planar_2r');
  await page.waitForFunction(() => window.appell.state.modelId === 'planar_2r' && document.querySelector('#viewer-notice').hidden);
  await idle(page);
  rmSync(dir, { recursive: true, force: true });
  await page.close();
});

// The same folder with its base mesh as an ASCII STL in capitals ("SOLID … FACET NORMAL …"),
// as some CAD exporters write it, and its normals left 0 0 0, as some leave them: drawn with all
// its triangles, lit in the URDF's steel blue, as the server reads and draws it.
test('an ASCII STL written in capitals, without normals, is drawn whole and lit', async () => {
  const { page, problems } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  const { dir } = writeRobotFolder();
  const stl = path.join(dir, 'demo_description/meshes/base.stl');
  const binary = readFileSync(stl);
  const triangles = binary.readUInt32LE(80);
  let text = 'SOLID BASE\n';
  for (let t = 0; t < triangles; ++t) {
    const at = 84 + 50 * t, f = (k) => binary.readFloatLE(at + 4 * k).toExponential(7).toUpperCase();
    text += ' FACET NORMAL 0 0 0\n  OUTER LOOP\n';
    for (let v = 1; v <= 3; ++v) text += `   VERTEX ${f(3 * v)} ${f(3 * v + 1)} ${f(3 * v + 2)}\n`;
    text += '  ENDLOOP\n ENDFACET\n';
  }
  writeFileSync(stl, text + 'ENDSOLID BASE\n');
  await page.setInputFiles('#urdf-folder', dir);
  await page.waitForFunction(() => window.appell.state.model?.name === 'demo (your file)');
  await idle(page);
  const drawn = await page.evaluate(() => ({ missing: window.appell.missingMeshes(), vertices: window.appell.verticesOf('base_link') }));
  assert.deepEqual(drawn.missing, []);
  assert.equal(drawn.vertices, 3 * triangles);
  await page.evaluate(() => window.appell.renderNow());
  const png = PNG.sync.read(await page.locator('#viewer canvas').screenshot());
  let blue = 0;
  for (let i = 0; i < png.data.length; i += 4) if (png.data[i + 2] > png.data[i] + 60 && png.data[i + 2] > png.data[i + 1] + 30) blue++;
  assert.ok(blue > 500, `blue ${blue} pixels`);
  assert.deepEqual(problems, []);
  rmSync(dir, { recursive: true, force: true });
  await page.close();
});

// The tool path traces the hand of an arm whose fingers come after it in the file (as Panda's
// do), named as a gripper's parts (as Fetch's are), the flange of the bundled FANUC; a robot
// with no such name, its last link.
test('the tool path follows the hand, not the fingers listed after it', async () => {
  const { page, problems } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  assert.equal(await page.evaluate(() => window.appell.toolLink()), 'flange');
  const inertial = '<inertial><mass value="0.5"/><inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial>';
  const revolute = (name, parent, child, z) => `<joint name="${name}" type="revolute"><parent link="${parent}"/><child link="${child}"/>
      <origin xyz="0 0 ${z}"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="2"/></joint>`;
  const urdf = `<robot name="arm_with_hand">
    <link name="base_link"/><link name="link1">${inertial}</link><link name="link2">${inertial}</link>
    <link name="arm_hand">${inertial}</link><link name="l_gripper_finger_link">${inertial}</link><link name="r_gripper_finger_link">${inertial}</link>
    ${revolute('j1', 'base_link', 'link1', 0.3)}${revolute('j2', 'link1', 'link2', 0.4)}
    <joint name="hand_joint" type="fixed"><parent link="link2"/><child link="arm_hand"/><origin xyz="0 0 0.3"/></joint>
    <joint name="finger1" type="prismatic"><parent link="arm_hand"/><child link="l_gripper_finger_link"/><origin xyz="0 0 0.05"/>
      <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/></joint>
    <joint name="finger2" type="prismatic"><parent link="arm_hand"/><child link="r_gripper_finger_link"/><origin xyz="0 0 0.05"/>
      <axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/><mimic joint="finger1"/></joint>
  </robot>`;
  await dropUrdf(page, 'arm_with_hand.urdf', urdf);
  await page.waitForFunction(() => window.appell.state.dropped?.id === 'file:arm_with_hand.urdf');
  await idle(page);
  assert.equal(await page.evaluate(() => window.appell.toolLink()), 'arm_hand');
  await page.selectOption('#model-select', 'planar_2r');
  await page.waitForFunction(() => window.appell.state.modelId === 'planar_2r');
  await idle(page);
  assert.equal(await page.evaluate(() => window.appell.toolLink()), 'lower');
  assert.deepEqual(problems, []);
  await page.close();
});

// A dropped arm's first move keeps to its speed limits: a continuous joint (no range: a quarter
// turn, 1.571 rad) limited to 1 rad/s needs 3.0 s at the quintic's peak speed, 15/8 · Δq /
// duration (2.946 s, up to the next 0.1 s), where the robots bundled keep 1 s.
test('the default move of a dropped robot keeps to its speed limits', async () => {
  const { page, problems } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  const inertial = '<inertial><mass value="1"/><inertia ixx="1e-2" iyy="1e-2" izz="1e-2" ixy="0" ixz="0" iyz="0"/></inertial>';
  const urdf = `<robot name="wrists">
    <link name="base_link"/><link name="a">${inertial}</link><link name="b">${inertial}</link>
    <joint name="turn" type="continuous"><parent link="base_link"/><child link="a"/><axis xyz="0 0 1"/>
      <limit effort="10" velocity="1.0"/></joint>
    <joint name="wide" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
      <limit lower="-6.283185307179586" upper="6.283185307179586" effort="10" velocity="3.14159"/></joint>
  </robot>`;
  await dropUrdf(page, 'wrists.urdf', urdf);
  await page.waitForFunction(() => window.appell.state.dropped?.id === 'file:wrists.urdf' && window.appell.state.current);
  await idle(page);
  const shown = await page.evaluate(() => {
    const { request, result } = window.appell.state.current;
    const peak = (j) => Math.max(...Array.from(result.qd, (row) => Math.abs(row[j])));
    return { trajectory: request.trajectory, warnings: result.warnings, peaks: [peak(0), peak(1)] };
  });
  assert.deepEqual(shown.trajectory.goal, [1.571, 3.142]);
  assert.equal(shown.trajectory.duration, 3);
  assert.deepEqual(shown.warnings.filter((w) => w.kind === 'velocity_limit'), []);
  assert.ok(Math.abs(shown.peaks[0] - (1.875 * 1.571) / 3) < 1e-3, `peak speed of turn ${shown.peaks[0]}`); // 0.982 rad/s
  assert.ok(shown.peaks[1] <= 3.14159, `peak speed of wide ${shown.peaks[1]}`);
  assert.deepEqual(problems, []);
  await page.close();
});

// A gripper's second finger mirrors the first (URDF <mimic>): it has no coordinate, so no
// slider, but its row in the joints table says whom it follows and shows where it is.
test('the joints table lists a mimic joint with its rule and its position', async () => {
  const { page, problems } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  const inertial = '<inertial><mass value="0.2"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>';
  const urdf = `<robot name="gripper">
    <link name="base_link">${inertial}</link><link name="left">${inertial}</link><link name="right">${inertial}</link>
    <joint name="left_slide" type="prismatic"><parent link="base_link"/><child link="left"/><axis xyz="0 1 0"/>
      <limit lower="0" upper="0.04" effort="20" velocity="0.1"/></joint>
    <joint name="right_slide" type="prismatic"><parent link="base_link"/><child link="right"/><axis xyz="0 1 0"/>
      <limit lower="-0.05" upper="0.01" effort="20" velocity="0.1"/><mimic joint="left_slide" multiplier="-1" offset="0.01"/></joint>
  </robot>`;
  await dropUrdf(page, 'gripper.urdf', urdf);
  await page.waitForFunction(() => window.appell.state.dropped?.id === 'file:gripper.urdf');
  await idle(page);
  const rows = await page.$$eval('#joint-table tbody tr', (trs) =>
    trs.map((tr) => ({ name: tr.querySelector('.jname').textContent, mimic: tr.classList.contains('mimic'),
      slider: !!tr.querySelector('input'), rule: tr.querySelector('.jpose').title, text: tr.querySelector('output').textContent })));
  assert.deepEqual(rows.map((r) => [r.name, r.mimic, r.slider]), [['left_slide', false, true], ['right_slide', true, false]]);
  assert.equal(rows[1].rule, '= -1 · left_slide + 0.01');
  assert.equal(rows[1].text, '0.010'); // at q = 0: −1 · 0 + 0.01
  await page.evaluate(() => {
    const slider = document.querySelector('#joint-table input[data-joint="left_slide"]');
    slider.value = '0.03';
    slider.dispatchEvent(new Event('input'));
  });
  assert.equal(await page.textContent('#joint-table tr.mimic output'), '-0.020');
  assert.deepEqual(problems, []);
  await page.close();
});

// Browser tests of the editor's "simulate" trajectory type against the real `appell serve`:
// forward simulations of order 1, 2 and 3 built from the page's fields, the arm and the plots
// animated from the response, the integrator's report in the summary, compare, the server's
// errors by their fields, and the URL fragment. Values are read from the page and compared
// with direct API calls and with what the physics implies.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { liveServerAndBrowser, openPage, idle, postEnergy } from './harness.mjs';

const live = liveServerAndBrowser();

const numberIn = async (page, selector) => Number((await page.locator(selector).textContent()).trim());
const rel = (a, b) => Math.abs(a - b) / Math.max(Math.abs(b), 1e-300);

async function computeAndWait(page) {
  await page.click('#compute');
  await page.waitForFunction(() => !window.appell.state.busy);
  await idle(page);
}

// The page at rest in the zero pose, "simulate" chosen (q from the pose sliders).
async function simulationPage() {
  const opened = await openPage(live.browser.context, live.server.url);
  const { page } = opened;
  await idle(page);
  await page.click('#pose-zero');
  await page.selectOption('#traj-type', 'simulation');
  return opened;
}

// joint j of the arm in the 3D scene at time t
async function armAt(page, t, joint) {
  return page.evaluate(({ t, joint }) => {
    window.appell.setTime(t);
    return window.appell.armJointAngle(joint);
  }, { t, joint });
}

test('simulate, order 2: a constant torque rate on joint_2 moves the arm as t³; the summary shows the integrator’s report', async () => {
  const { page, problems } = await simulationPage();
  // its fields: order, duration, tolerance, the initial state from the pose, a law per joint
  assert.ok(await page.locator('#sim-editor').isVisible());
  assert.ok(await page.locator('#sim-order').isVisible());
  assert.ok(!(await page.locator('#poly-editor').isVisible()));
  assert.ok(!(await page.locator('#traj-degree').isVisible()));
  const joints = await page.evaluate(() => window.appell.state.model.joints.map((j) => j.name));
  assert.equal(joints.length, 5);
  for (const name of joints) assert.equal(await page.inputValue(`[aria-label="initial q ${name}"]`), '0');
  assert.equal(await page.locator('input[data-state="qdd"]').count(), 0, 'order 1 has no q̈ fields');
  assert.match(await page.locator('#sim-law-label').textContent(), /τ.*N·m/);

  await page.selectOption('#sim-order', '2');
  assert.equal(await page.locator('input[data-state="qdd"]').count(), joints.length);
  assert.equal(await page.locator('input[data-state="qddd"]').count(), 0);
  assert.match(await page.locator('#sim-law-label').textContent(), /dτ\/dt.*N·m\/s/);
  await page.fill('#sim-duration', '0.1');
  await page.fill('#traj-samples', '21');
  await page.fill('[aria-label="law value joint_2"]', '20');
  await computeAndWait(page);

  // (the page keeps CBOR's typed arrays: resultDocument() is its result as the JSON document)
  const { request, result, error } = await page.evaluate(() => ({ request: window.appell.state.request, result: window.appell.resultDocument(), error: window.appell.state.error }));
  assert.equal(error, null);
  assert.deepEqual(request.trajectory, {
    type: 'simulation',
    order: 2,
    duration: 0.1,
    samples: 21,
    initial: { q: [0, 0, 0, 0, 0], qd: [0, 0, 0, 0, 0], qdd: [0, 0, 0, 0, 0] },
    generalized_force_rate: { constant: [0, 20, 0, 0, 0] },
  });
  const api = (await postEnergy(live.server, request)).body;
  assert.deepEqual(result.q, api.q);
  assert.equal(result.time.length, 21);

  // from rest (q̇ = q̈ = 0) τ(0) holds the arm: M q⃛ = dτ/dt at t = 0, so Δq grows as t³
  // (a half of the time, an eighth of the way) and joint_2 turns the way it is pushed
  const j2 = joints.indexOf('joint_2');
  const a0 = await armAt(page, 0, 'joint_2');
  const aHalf = await armAt(page, 0.05, 'joint_2');
  const aEnd = await armAt(page, 0.1, 'joint_2');
  assert.ok(Math.abs(a0) < 1e-9, `joint_2 at t = 0: ${a0}`);
  assert.ok(aEnd > 1e-4, `joint_2 at t = 0.1 s: ${aEnd}`);
  assert.ok(Math.abs(aEnd - api.q[20][j2]) < 1e-6, `the arm ${aEnd}, the API ${api.q[20][j2]}`);
  const ratio = aEnd / aHalf;
  assert.ok(ratio > 7.6 && ratio < 8.4, `Δq(0.1 s)/Δq(0.05 s) = ${ratio}, t³ gives 8`);
  assert.ok(api.qd[20][j2] > 0 && Math.abs(api.qdd[0][j2]) < 1e-9);
  // the plots drew it: energies, forces and joint motion
  assert.ok((await page.locator('figure.chart canvas').count()) >= 13);
  assert.match(await page.locator('figure[data-chart="energy-2"] .chart-peak').textContent(), /peak/);
  assert.equal(await numberIn(page, '#time-end'), 0.1);

  // the integrator's report as the API gives it
  const s = (await page.evaluate(() => window.appell.summary())).simulation;
  assert.ok(s.steps > 0, `steps: ${s.steps}`);
  assert.equal(s.steps, api.simulation.steps);
  assert.equal(s.rejected_steps, api.simulation.rejected_steps);
  assert.ok(s.worst_error > 0 && s.worst_error <= 1, `worst error ${s.worst_error} tolerances`);
  assert.ok(rel(s.worst_error, api.simulation.worst_error) < 5e-4);
  assert.ok(rel(s.energy_scale, api.simulation.energy_scale) < 5e-4);
  assert.ok(s.energy_balance_relative < 1e-6, `energy balance residual / scale: ${s.energy_balance_relative}`);
  // τ(0): the generalized force at t = 0 of the response, gravity's (the arm at rest)
  const tau0 = api.simulation.initial_generalized_force;
  assert.equal(tau0.length, joints.length);
  const scale = Math.max(...tau0.map(Math.abs));
  assert.ok(scale > 1, `gravity loads the arm: ${tau0}`);
  tau0.forEach((v, j) => {
    assert.ok(Math.abs(s.initialForce[0][j] - v) <= 5e-4 * scale, `τ(0) of ${joints[j]}: page ${s.initialForce[0][j]}, API ${v}`);
    assert.ok(Math.abs(api.generalized_force['0'][0][j] - v) <= 1e-9 * scale);
  });
  assert.equal(s.initialForce[1], undefined, 'order 2 has no dτ/dt(0)');
  assert.deepEqual(s.limitEvents, []);
  assert.match(await page.locator('#summary .limit-events').textContent(), /no joint reaches/);
  assert.deepEqual(problems, []);
  await page.close();
});

test('compare: a free order-1 simulation (τ = 0) against a holding order-2 one (dτ/dt = 0), each order keeping its law', async () => {
  const { page } = await simulationPage();
  assert.ok(await page.isChecked('#compare'));
  await page.fill('#sim-duration', '0.3');
  await page.fill('#traj-samples', '31');
  await computeAndWait(page); // order 1, τ = 0: the arm falls
  const free = await page.evaluate(() => window.appell.state.current.result);
  assert.deepEqual(free.simulation.order, 1);

  await page.selectOption('#sim-order', '2');
  await computeAndWait(page); // order 2 from rest, dτ/dt = 0: τ stays τ(0), gravity's, and holds
  const { held, ghost, error } = await page.evaluate(() => ({ held: window.appell.state.current.result, ghost: window.appell.state.ghost?.result, error: window.appell.state.error }));
  assert.equal(error, null);
  assert.equal(ghost.simulation.order, 1);
  const n = held.joints.length, last = held.time.length - 1;
  for (let j = 0; j < n; j++) assert.ok(Math.abs(held.q[last][j]) < 1e-6, `order 2 holds ${held.joints[j]}: ${held.q[last][j]}`);
  const fell = Math.max(...free.q[last].map(Math.abs));
  assert.ok(fell > 0.01, `order 1 falls: ${free.q[last]}`);
  // the arm in the scene: still at the end of the order-2 run
  assert.ok(Math.abs(await armAt(page, 0.3, 'joint_3')) < 1e-6);

  // the page shows both: the summary's head and "prev." column, the charts' ghost series
  assert.match(await page.locator('#summary .summary-head').textContent(), /simulation of order 2.*simulation of order 1/s);
  const sum = await page.evaluate(() => window.appell.summary());
  assert.equal(sum.simulation.steps, held.simulation.steps);
  assert.equal(sum.ghostSimulation.steps, free.simulation.steps);
  assert.ok(sum.ghost['0'].peak > 0);
  assert.match(await page.locator('figure[data-chart="energy-0"] .u-legend').textContent(), /prev\. sim\. order 1 · 0\.3 s/);
  assert.match(await page.locator('figure[data-chart="motion-q"] .u-legend').textContent(), /joint_2 \(prev\.\)/);

  // each order keeps its law; the initial state is shared; other types keep theirs
  await page.fill('[aria-label="law value joint_2"]', '5');
  await page.selectOption('#sim-order', '1');
  assert.equal(await page.inputValue('[aria-label="law value joint_2"]'), '0');
  await page.selectOption('#sim-order', '3');
  assert.equal(await page.locator('input[data-state="qddd"]').count(), n);
  assert.match(await page.locator('#sim-law-label').textContent(), /d²τ\/dt².*N·m\/s²/);
  await page.selectOption('#sim-order', '2');
  assert.equal(await page.inputValue('[aria-label="law value joint_2"]'), '5');
  await page.selectOption('#traj-type', 'polynomial');
  assert.ok(!(await page.locator('#sim-editor').isVisible()));
  assert.equal(await page.inputValue('#traj-duration'), '0.811'); // the preset's, untouched
  await computeAndWait(page);
  assert.equal(await page.evaluate(() => window.appell.state.request.trajectory.type), 'polynomial');
  await page.selectOption('#traj-type', 'simulation');
  assert.equal(await page.inputValue('#sim-order'), '2');
  assert.equal(await page.inputValue('#sim-duration'), '0.3');
  assert.equal(await page.inputValue('[aria-label="law value joint_2"]'), '5');
  await page.close();
});

test('an order-2 simulation cannot go without q̈ from the page; bad inputs show the server’s message by their field', async () => {
  const { page } = await simulationPage();
  await page.selectOption('#sim-order', '2');
  await page.fill('#sim-duration', '0.2');
  await page.fill('#traj-samples', '11');
  // every joint has its q̈ field, and the request always carries them
  const joints = await page.evaluate(() => window.appell.state.model.joints.map((j) => j.name));
  for (const name of joints) assert.ok(await page.locator(`[aria-label="initial qdd ${name}"]`).isVisible());
  await computeAndWait(page);
  assert.equal(await page.evaluate(() => window.appell.state.error), null);
  assert.equal((await page.evaluate(() => window.appell.state.request.trajectory.initial.qdd)).length, joints.length);
  // what the server says of a request without it (the page cannot send one)
  const { initial, ...rest } = await page.evaluate(() => window.appell.state.request.trajectory);
  const without = await postEnergy(live.server, { model: 'fanuc_lrmate200ic5h', trajectory: { ...rest, initial: { q: initial.q, qd: initial.qd } } });
  assert.equal(without.status, 422);
  assert.equal(without.body.error.field, '/trajectory/initial/qdd');

  // an emptied q̈ field: the server's message by the initial state, the field marked
  await page.fill('[aria-label="initial qdd joint_2"]', '');
  await computeAndWait(page);
  const sent = await page.evaluate(() => window.appell.state.request);
  const api = await postEnergy(live.server, sent);
  assert.ok(api.status >= 400 && api.status < 500);
  assert.equal(api.body.error.field, '/trajectory/initial/qdd/1');
  const slot = page.locator('.field[data-field="/trajectory/initial"] > .field-error');
  assert.equal((await slot.textContent()).trim(), api.body.error.message);
  assert.ok(await slot.isVisible());
  assert.match(await page.getAttribute('[aria-label="initial qdd joint_2"]', 'class'), /invalid/);
  assert.match(await page.locator('#status').textContent(), /\/trajectory\/initial\/qdd\/1/);
  await page.fill('[aria-label="initial qdd joint_2"]', '0');

  // a coefficient that is no number, in a polynomial law
  await page.selectOption('[aria-label="law kind joint_3"]', 'polynomial');
  await page.fill('[aria-label="law coefficients joint_3"]', '1, x');
  await computeAndWait(page);
  const bad = await postEnergy(live.server, await page.evaluate(() => window.appell.state.request));
  assert.equal(bad.body.error.field, '/trajectory/generalized_force_rate/polynomial/2/1');
  const lawSlot = page.locator('.field[data-field="/trajectory/generalized_force_rate"] > .field-error');
  assert.equal((await lawSlot.textContent()).trim(), bad.body.error.message);
  assert.match(await page.getAttribute('[aria-label="law coefficients joint_3"]', 'class'), /invalid/);
  assert.equal((await slot.textContent()).trim(), '', 'the q̈ message is gone');
  await page.fill('[aria-label="law coefficients joint_3"]', '1, 0.5');

  // a negative duration: the message by the simulation's duration (the polynomial's is hidden)
  await page.fill('#sim-duration', '-1');
  await computeAndWait(page);
  const neg = await postEnergy(live.server, await page.evaluate(() => window.appell.state.request));
  assert.equal(neg.body.error.field, '/trajectory/duration');
  const durSlot = page.locator('#sim-duration-field > .field-error');
  assert.equal((await durSlot.textContent()).trim(), neg.body.error.message);
  assert.ok(await durSlot.isVisible());
  assert.match(await page.getAttribute('#sim-duration', 'class'), /invalid/);
  await page.close();
});

test('an order-3 simulation with a ramp law survives the URL fragment, fields and result alike', async () => {
  const { page } = await simulationPage();
  await page.selectOption('#sim-order', '3');
  await page.fill('#sim-duration', '0.25');
  await page.fill('#traj-samples', '26');
  await page.fill('#sim-tolerance', '1e-8');
  await page.fill('[aria-label="initial qd joint_1"]', '0.2');
  await page.selectOption('[aria-label="law kind joint_3"]', 'ramp');
  await page.fill('[aria-label="law value at 0 joint_3"]', '-1');
  await page.fill('[aria-label="law slope joint_3"]', '4');
  await computeAndWait(page);
  const sent = await page.evaluate(() => window.appell.state.request);
  assert.equal(await page.evaluate(() => window.appell.state.error), null);
  assert.equal(sent.trajectory.tolerance, 1e-8);
  assert.deepEqual(sent.trajectory.initial.qd, [0.2, 0, 0, 0, 0]);
  assert.deepEqual(sent.trajectory.initial.qddd, [0, 0, 0, 0, 0]);
  assert.deepEqual(sent.trajectory.generalized_force_rate2, { polynomial: [[0], [0], [-1, 4], [0], [0]] });
  // at order 3 the initial state implies τ(0) and dτ/dt(0): both shown
  const s = (await page.evaluate(() => window.appell.summary())).simulation;
  const api = (await postEnergy(live.server, sent)).body;
  assert.equal(s.initialForce[1].length, 5);
  assert.equal(api.simulation.initial_generalized_force_rate.length, 5);
  // joint_1 (a vertical axis) starts turning at 0.2 rad/s
  assert.ok(Math.abs(api.q[25][0] - 0.2 * 0.25) < 0.01, `joint_1 at the end: ${api.q[25][0]}`);

  const url = page.url();
  const second = await openPage(live.browser.context, url);
  await idle(second.page);
  assert.deepEqual(await second.page.evaluate(() => window.appell.state.request), sent);
  assert.equal(await second.page.inputValue('#traj-type'), 'simulation');
  assert.equal(await second.page.inputValue('#sim-order'), '3');
  assert.equal(await second.page.inputValue('#sim-duration'), '0.25');
  assert.equal(await second.page.inputValue('#sim-tolerance'), '1e-8');
  assert.equal(await second.page.inputValue('[aria-label="law kind joint_3"]'), 'ramp');
  assert.equal(await second.page.inputValue('[aria-label="law slope joint_3"]'), '4');
  assert.equal(await second.page.inputValue('[aria-label="initial qd joint_1"]'), '0.2');
  assert.deepEqual((await second.page.evaluate(() => window.appell.summary())).simulation, s);
  assert.deepEqual(second.problems, []);
  await second.page.close();
  await page.close();
});

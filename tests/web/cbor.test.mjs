// The page asks POST /api/v1/energy for CBOR (series as float64 typed arrays) and plots the
// same numbers as the JSON answer; JSON stays its fallback.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { liveServerAndBrowser, openPage, idle, postEnergy } from './harness.mjs';

const live = liveServerAndBrowser();

const isEnergyPost = (r) => r.url().endsWith('/api/v1/energy') && r.method() === 'POST';

// What the page shows and keeps of its result: the plotted values at sample k, joint j.
function shown(page, k, j) {
  return page.evaluate(
    ([k, j]) => {
      const a = window.appell;
      const r = a.state.current.result;
      return {
        error: a.state.error,
        request: a.state.request,
        encoding: a.resultEncoding(),
        typed: { time: ArrayBuffer.isView(r.time), energy: ArrayBuffer.isView(r.energy['2']), qRow: ArrayBuffer.isView(r.q[k]) },
        // views of the one answer, not copies (the server aligns the arrays' bytes)
        inPlace: ArrayBuffer.isView(r.time) && r.time.buffer === r.energy['2'].buffer && r.time.buffer.byteLength > 10 * r.time.byteLength,
        samples: r.time.length,
        time: a.plotted('energy-2', 0, k),
        energy2: a.plotted('energy-2', 1, k),
        q: a.plotted('motion-q', 1 + j, k),
        force: a.plotted('force-0', 1 + j, k),
        share: a.plotted('share', 1, k),
        document: a.resultDocument(),
      };
    },
    [k, j],
  );
}

function assertMatchesJson(s, body, k, j) {
  assert.equal(s.error, null);
  assert.equal(s.samples, body.time.length);
  assert.equal(s.time, body.time[k]);
  assert.equal(s.energy2, body.energy['2'][k]);
  assert.equal(s.q, body.q[k][j]);
  assert.equal(s.force, body.generalized_force['0'][k][j]);
  assert.equal(s.share, body.energy_by_link[Object.keys(body.energy_by_link).includes('2') ? '2' : '0'][k][0]);
  // what the JSON export writes is the JSON answer
  assert.deepEqual(s.document, body);
}

test('Compute asks for CBOR, gets CBOR, keeps typed arrays and plots the JSON answer’s numbers', async () => {
  const { page, problems } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  const [response] = await Promise.all([page.waitForResponse((r) => isEnergyPost(r.request())), page.click('#compute')]);
  await idle(page);
  assert.match(response.request().headers()['accept'] ?? '', /application\/cbor/);
  assert.equal(response.status(), 200);
  assert.match(response.headers()['content-type'] ?? '', /^application\/cbor/);

  const k = 57, j = 1;
  const s = await shown(page, k, j);
  assert.equal(s.encoding, 'cbor');
  assert.deepEqual(s.typed, { time: true, energy: true, qRow: true });
  assert.equal(s.inPlace, true);
  const json = await postEnergy(live.server, s.request);
  assert.equal(json.status, 200);
  assertMatchesJson(s, json.body, k, j);
  assert.ok(s.energy2 > 0, `E(2) at sample ${k}: ${s.energy2}`);
  // the log axis drops non-positive values (gaps, which a Float64Array cannot hold)
  await page.click('[data-chart="energy-2"] .log-toggle');
  assert.equal(await page.evaluate((k) => window.appell.plotted('energy-2', 1, k), k), json.body.energy['2'][k]);
  assert.deepEqual(problems, []);
  await page.close();
});

test('JSON stays the fallback: a JSON answer, and a CBOR answer that does not decode (asked again as JSON)', async () => {
  const { page, problems } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  const k = 120, j = 2;

  // a server that answers JSON only
  await page.route('**/api/v1/energy', (route) => route.continue({ headers: { ...route.request().headers(), accept: 'application/json' } }));
  await page.click('#compute');
  await page.waitForFunction(() => !window.appell.state.busy);
  await idle(page);
  let s = await shown(page, k, j);
  assert.equal(s.encoding, 'json');
  const json = await postEnergy(live.server, s.request);
  assertMatchesJson(s, json.body, k, j);

  // a CBOR answer cut short: the page asks again for JSON
  await page.unroute('**/api/v1/energy');
  const accepts = [];
  await page.route('**/api/v1/energy', (route) => {
    const accept = route.request().headers()['accept'] ?? '';
    accepts.push(accept);
    if (accept.includes('cbor')) return route.fulfill({ status: 200, contentType: 'application/cbor', body: Buffer.from('a16474696d65d85658', 'hex') });
    return route.continue();
  });
  await page.click('#compute');
  await page.waitForFunction(() => !window.appell.state.busy);
  await idle(page);
  assert.equal(accepts.length, 2);
  assert.match(accepts[0], /application\/cbor/);
  assert.equal(accepts[1], 'application/json');
  s = await shown(page, k, j);
  assert.equal(s.encoding, 'json');
  assertMatchesJson(s, json.body, k, j);
  assert.match(await page.locator('#status').textContent(), /✓ 201 samples/);
  assert.deepEqual(problems, []);
  await page.close();
});

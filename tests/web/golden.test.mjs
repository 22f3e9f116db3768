// Pixels: the 3D canvas against a golden image, and the whole page at 1280×800 for the README.
//
// The golden image pins everything that moves: viewport 1280×800, device scale factor 1, the
// canvas at 560×400 CSS px (fixed at the page's top left, over the layout), the camera
// (azimuth, elevation, distance, target), the timeline at t = 0.300 s of the seed's move
// (paused), the HTML overlays on the canvas hidden; Chromium runs SwiftShader with the flags
// of harness.mjs. UPDATE_GOLDEN=1 rewrites the image (the screenshot is cropped to the canvas).
//
// Tolerance: a pixel differs when one of its channels is off by more than 40 (of 255); the
// test fails when more than 0.15 % of the pixels (336 of 560×400) differ. Runs on this
// machine are identical (0 pixels, largest channel difference 0), so the slack only absorbs
// small rasterisation changes along anti-aliased edges (another SwiftShader or Chromium
// build). Moving the timeline by 5 ms around t = 0.3 s (joint 3 by ≈ 0.03 rad, under 2°)
// already changes ≈ 0.35 % of the pixels, and the test checks that it fails: a wrong pose, a
// missing link, another camera or other lighting cannot pass.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, writeFileSync, mkdirSync, existsSync } from 'node:fs';
import path from 'node:path';
import { tmpdir } from 'node:os';
import { liveServerAndBrowser, openPage, idle, REPO, PNG } from './harness.mjs';

const GOLDEN = path.join(REPO, 'tests/web/golden/fanuc-negrean2015-t0.300.png');
const PAGE_SHOT = path.join(REPO, 'renders/web/visualizer.png');
const CHANNEL_TOLERANCE = 40;
const PIXEL_FRACTION = 0.0015;
const GOLDEN_VIEW = { azimuth: -68, elevation: 14, distance: 2.3, target: [0.07, 0, 0.55] };

const live = liveServerAndBrowser();

// The canvas at a pinned size, camera and time; returns the PNG bytes.
async function canvasShot(page, t) {
  await page.addStyleTag({
    content: `.viewer { position: fixed !important; left: 0 !important; top: 0 !important; z-index: 1000 !important;
                        width: 560px !important; height: 400px !important; flex: none !important; border-radius: 0 !important; }
              .viewer-tools, .viewer-legend { visibility: hidden !important; }`,
  });
  await page.evaluate(
    async ({ view, t }) => {
      window.appell.pause();
      window.appell.setTime(t);
      await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))); // resize observed
      window.appell.setView(view);
      window.appell.renderNow();
      await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
    },
    { view: GOLDEN_VIEW, t },
  );
  return page.locator('#viewer canvas').screenshot({ animations: 'disabled', caret: 'hide' });
}

function compare(a, b) {
  const A = PNG.sync.read(a), B = PNG.sync.read(b);
  if (A.width !== B.width || A.height !== B.height) return { sizeMismatch: `${A.width}×${A.height} vs ${B.width}×${B.height}` };
  const diff = new PNG({ width: A.width, height: A.height });
  let differing = 0, maxDelta = 0;
  for (let i = 0; i < A.data.length; i += 4) {
    const d = Math.max(Math.abs(A.data[i] - B.data[i]), Math.abs(A.data[i + 1] - B.data[i + 1]), Math.abs(A.data[i + 2] - B.data[i + 2]));
    maxDelta = Math.max(maxDelta, d);
    const bad = d > CHANNEL_TOLERANCE;
    if (bad) differing++;
    diff.data[i] = bad ? 255 : A.data[i] * 0.3;
    diff.data[i + 1] = bad ? 0 : A.data[i + 1] * 0.3;
    diff.data[i + 2] = bad ? 0 : A.data[i + 2] * 0.3;
    diff.data[i + 3] = 255;
  }
  return { fraction: differing / (A.width * A.height), differing, maxDelta, diff: PNG.sync.write(diff), width: A.width, height: A.height };
}

test('the 3D canvas matches the golden image', async (t) => {
  const { page, problems } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  const shot = await canvasShot(page, 0.3);
  const size = PNG.sync.read(shot);
  assert.equal(size.width, 560);
  assert.equal(size.height, 400);
  if (process.env.UPDATE_GOLDEN === '1' || !existsSync(GOLDEN)) {
    if (process.env.UPDATE_GOLDEN !== '1') assert.fail(`no golden image at ${GOLDEN}: run with UPDATE_GOLDEN=1 to create it`);
    mkdirSync(path.dirname(GOLDEN), { recursive: true });
    writeFileSync(GOLDEN, shot);
  }
  const r = compare(shot, readFileSync(GOLDEN));
  if (r.sizeMismatch) assert.fail(`canvas size changed: ${r.sizeMismatch}`);
  t.diagnostic(`golden: ${r.differing} of ${r.width * r.height} pixels differ (${(r.fraction * 100).toFixed(3)} %), largest channel difference ${r.maxDelta}`);
  if (r.fraction > PIXEL_FRACTION) {
    const out = path.join(tmpdir(), 'appell-golden');
    mkdirSync(out, { recursive: true });
    writeFileSync(path.join(out, 'actual.png'), shot);
    writeFileSync(path.join(out, 'diff.png'), r.diff);
    assert.fail(`${(r.fraction * 100).toFixed(3)} % of the pixels differ by more than ${CHANNEL_TOLERANCE} (limit ${PIXEL_FRACTION * 100} %); actual and diff in ${out}`);
  }
  // the golden image would catch a wrong pose: 5 ms later the canvas is measurably different
  const later = compare(await canvasShot(page, 0.305), readFileSync(GOLDEN));
  t.diagnostic(`5 ms later: ${(later.fraction * 100).toFixed(3)} % of the pixels differ`);
  assert.ok(later.fraction > PIXEL_FRACTION, `moving the arm changed only ${(later.fraction * 100).toFixed(3)} % of the pixels`);
  assert.deepEqual(problems, []);
  await page.close();
});

test('a screenshot of the whole page at 1280×800 after computing the preset', async () => {
  const { page, problems } = await openPage(live.browser.context, live.server.url);
  await idle(page);
  // degree 7 first, so that the seed's degree-5 move is shown against its ghost
  await page.selectOption('#preset-select', 'negrean2015_degree7');
  await page.click('#compute');
  await idle(page);
  await page.selectOption('#preset-select', 'negrean2015');
  await page.click('#compute');
  await page.waitForFunction(() => !window.appell.state.busy);
  await idle(page);
  await page.evaluate(() => window.appell.setTime(0.3));
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  mkdirSync(path.dirname(PAGE_SHOT), { recursive: true });
  const png = await page.screenshot({ path: PAGE_SHOT, animations: 'disabled', caret: 'hide' });
  const img = PNG.sync.read(png);
  assert.equal(img.width, 1280);
  assert.equal(img.height, 800);
  assert.match(await page.locator('#summary [data-peak="2"]').textContent(), /^1\.099e5$/);
  assert.ok(await page.locator('#summary [data-ghost-peak="2"]').count());
  assert.deepEqual(problems, []);
  await page.close();
});

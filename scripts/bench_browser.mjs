#!/usr/bin/env node
// End-to-end browser benchmark (a measurement, not a test): Compute → every plot drawn, in
// headless Chromium against a real `appell serve`, for the seed's preset at 201 and at 10,001
// samples, with the page's CBOR answers and with JSON only (`?encoding=json`, web/js/api.js).
//
//   node scripts/bench_browser.mjs [--repeat N] [--warmup N] [--samples 201,10001] [--preset ID] [--no-compare]
//
// The binary is $APPELL_BINARY or build/appell, Chromium $CHROMIUM or /usr/bin/chromium, and
// web/node_modules must be installed (scripts/setup.sh); the server and browser are started as
// the browser tests start them (tests/web/harness.mjs). Each case opens the page on the preset
// with its samples (#request=…), lets it compute once (not counted), presses Compute --warmup
// times (default 1) and then --repeat times (default 5), each time reading the page's own
// measures (web/js/main.js, window.appell.timing()), all from Compute sending its request:
// "plots" to every chart drawn (the first task after the result was shown: uPlot draws in
// microtasks) — the median/min/max columns; "painted" to the next frame painted (in headless
// Chromium that frame waits for the 3D view's software WebGL, SwiftShader); "answer" to the
// response read and decoded. Bytes are the /energy response body's, from the page's resource
// timing (on the wire, and decoded). The page's defaults hold: "compare with previous" is
// on, so from the second Compute on the previous result is drawn too, as a ghost;
// --no-compare unticks it. Takes about a minute on a 2-core machine.
import { execFileSync } from 'node:child_process';
import { existsSync, readFileSync } from 'node:fs';
import os from 'node:os';
import { BINARY, CHROMIUM, startServer, startBrowser, openPage, idle } from '../tests/web/harness.mjs';

function options(argv) {
  const o = { repeat: 5, warmup: 1, samples: [201, 10001], preset: 'negrean2015', compare: true };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => {
      if (i + 1 >= argv.length) throw new Error(`${a} needs a value`);
      return argv[++i];
    };
    if (a === '--repeat') o.repeat = Math.max(1, parseInt(value(), 10));
    else if (a === '--warmup') o.warmup = Math.max(0, parseInt(value(), 10));
    else if (a === '--samples') o.samples = value().split(',').map((s) => parseInt(s.replace(/_/g, ''), 10));
    else if (a === '--preset') o.preset = value();
    else if (a === '--no-compare') o.compare = false;
    else if (a === '-h' || a === '--help') {
      console.log(readFileSync(new URL(import.meta.url), 'utf8').split('\n').slice(1).filter((l, i, all) => all.slice(0, i + 1).every((x) => x.startsWith('//'))).map((l) => l.replace(/^\/\/ ?/, '')).join('\n'));
      process.exit(0);
    } else throw new Error(`unknown argument "${a}" (see --help)`);
  }
  if (o.samples.some((n) => !Number.isInteger(n) || n < 2)) throw new Error('--samples: integers ≥ 2, comma separated');
  return o;
}

// Another build may be replacing the binary: wait for it a while.
async function waitForBinary(ms = 120000) {
  const deadline = Date.now() + ms;
  while (!existsSync(BINARY)) {
    if (Date.now() > deadline) throw new Error(`no appell binary at ${BINARY} (set APPELL_BINARY)`);
    await new Promise((r) => setTimeout(r, 1000));
  }
}

const base64url = (text) => Buffer.from(text, 'utf8').toString('base64').replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
const median = (xs) => {
  const s = [...xs].sort((a, b) => a - b);
  const m = s.length >> 1;
  return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
};
const ms = (x) => (x >= 100 ? x.toFixed(0) : x.toFixed(1));
const bytes = (n) => (n >= 1e6 ? `${(n / 1e6).toFixed(2)} MB` : n >= 1e3 ? `${(n / 1e3).toFixed(1)} kB` : `${n} B`);

function machine() {
  const info = readFileSync('/proc/cpuinfo', 'utf8');
  const field = (name) => info.match(new RegExp(`^${name}\\s*:\\s*(.*)$`, 'm'))?.[1]?.trim();
  const model = field('model name') ?? os.cpus()[0]?.model ?? 'unknown CPU';
  const family = field('cpu family');
  const mhz = field('cpu MHz');
  const cores = (info.match(/^processor\s*:/gm) ?? []).length || os.cpus().length;
  return `${model}${family ? `, family ${family}` : ''}${mhz ? `, ${Math.round(Number(mhz))} MHz` : ''}, ${cores} core(s), ${(os.totalmem() / 2 ** 30).toFixed(1)} GiB, load ${os.loadavg().map((l) => l.toFixed(2)).join(' ')}`;
}

function version(file, args) {
  try {
    return execFileSync(file, args, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'ignore'] }).trim().split('\n')[0];
  } catch {
    return 'unknown';
  }
}

// One Compute: the page's measure and the /energy response's sizes.
async function computeOnce(page) {
  await page.waitForTimeout(200); // the last frame's raster (software GL) done, the page idle
  const before = await page.evaluate(() => {
    performance.clearResourceTimings();
    return window.appell.timing().count;
  });
  await page.click('#compute');
  await page.waitForFunction((n) => window.appell.timing().count > n, before, { timeout: 60000 });
  await idle(page);
  return page.evaluate(() => {
    const a = window.appell;
    const entries = performance.getEntriesByType('resource').filter((e) => new URL(e.name).pathname === '/api/v1/energy');
    const e = entries[entries.length - 1];
    return {
      ...a.timing(),
      error: a.state.error,
      samples: a.state.current?.result?.time?.length,
      requests: entries.length,
      transfer: e?.transferSize ?? 0,
      encoded: e?.encodedBodySize ?? 0,
      decoded: e?.decodedBodySize ?? 0,
    };
  });
}

async function runCase(context, server, request, encoding, o) {
  const url = `${server.url}${encoding === 'json' ? '?encoding=json' : ''}#request=${base64url(JSON.stringify(request))}`;
  const { page, problems } = await openPage(context, url);
  const contentEncodings = new Set();
  page.on('response', (r) => {
    if (new URL(r.url()).pathname === '/api/v1/energy') contentEncodings.add(`${(r.headers()['content-type'] ?? '?').split(';')[0]}${r.headers()['content-encoding'] ? ` + ${r.headers()['content-encoding']}` : ''}`);
  });
  try {
    await idle(page); // the page computes the request of its address once on opening
    if (!o.compare) await page.uncheck('#compare');
    for (let i = 0; i < o.warmup; i++) await computeOnce(page);
    const runs = [];
    for (let i = 0; i < o.repeat; i++) runs.push(await computeOnce(page));
    for (const r of runs) {
      if (r.error) throw new Error(`the page shows an error: ${JSON.stringify(r.error)}`);
      if (r.encoding !== encoding) throw new Error(`the answer came as ${r.encoding}, not ${encoding}`);
      if (r.samples !== request.trajectory.samples) throw new Error(`${r.samples} samples shown, not ${request.trajectory.samples}`);
      if (r.requests !== 1) throw new Error(`${r.requests} /energy requests for one Compute`);
    }
    if (problems.length) throw new Error(`the page reported problems:\n  ${problems.join('\n  ')}`);
    return { runs, contentEncodings: [...contentEncodings] };
  } finally {
    await page.close();
  }
}

async function main() {
  const o = options(process.argv.slice(2));
  await waitForBinary();
  const started = Date.now();
  const server = await startServer();
  let browser = null;
  try {
    const presets = await (await fetch(server.url + 'api/v1/presets')).json();
    const preset = presets.find((p) => p.id === o.preset);
    if (!preset) throw new Error(`no preset "${o.preset}" (the server has ${presets.map((p) => p.id).join(', ')})`);
    browser = await startBrowser();
    const ua = await (async () => {
      const page = await browser.context.newPage();
      const s = await page.evaluate(() => navigator.userAgent);
      await page.close();
      return s;
    })();

    console.log(`machine:  ${machine()}`);
    console.log(`chromium: ${version(CHROMIUM, ['--version'])} (headless; ${ua.match(/HeadlessChrome\/[\d.]+|Chrome\/[\d.]+/)?.[0] ?? ua})`);
    console.log(`appell:   ${version(BINARY, ['--version'])} (${BINARY}); node ${process.version}`);
    console.log(`preset ${o.preset}: ${preset.request.model}, orders ${preset.request.orders?.join(',')}; ${o.warmup} warm-up + ${o.repeat} measured Compute(s) a case${o.compare ? ', compare with previous on (the page\'s default)' : ', compare with previous off'}\n`);

    const rows = [];
    for (const samples of o.samples) {
      for (const encoding of ['cbor', 'json']) {
        const request = structuredClone(preset.request);
        request.trajectory.samples = samples;
        const { runs, contentEncodings } = await runCase(browser.context, server, request, encoding, o);
        const total = runs.map((r) => r.plotsMs);
        const answer = runs.map((r) => r.responseMs);
        const painted = runs.map((r) => r.paintMs);
        const last = runs[runs.length - 1];
        const row = {
          case: `${samples.toLocaleString('en-US')} samples, ${encoding.toUpperCase()}`,
          median: median(total),
          min: Math.min(...total),
          max: Math.max(...total),
          answer: median(answer),
          painted: median(painted),
          transfer: last.transfer,
          encoded: last.encoded,
          decoded: last.decoded,
          type: contentEncodings.join(', '),
        };
        rows.push(row);
        console.error(`  ${row.case}: plots ${total.map(ms).join(' ')} ms; painted ${painted.map(ms).join(' ')} ms`);
      }
    }

    const header = ['case', 'median ms', 'min ms', 'max ms', 'answer ms', 'painted ms', 'response bytes (wire / decoded)', 'as'];
    const table = rows.map((r) => [r.case, ms(r.median), ms(r.min), ms(r.max), ms(r.answer), ms(r.painted), `${bytes(r.encoded)} / ${bytes(r.decoded)}`, r.type]);
    const widths = header.map((h, i) => Math.max(h.length, ...table.map((t) => t[i].length)));
    const line = (cells) => `| ${cells.map((c, i) => (i === 0 || i === cells.length - 1 ? c.padEnd(widths[i]) : c.padStart(widths[i]))).join(' | ')} |`;
    console.log(line(header));
    console.log(`|${widths.map((w, i) => (i === 0 || i === widths.length - 1 ? '-'.repeat(w + 1) + '-' : '-'.repeat(w + 1) + ':')).join('|')}|`);
    for (const t of table) console.log(line(t));
    console.log(`\nmedian/min/max: Compute sending its request → every plot drawn (web/js/main.js, measure "appell:compute-to-plots");`);
    console.log(`answer, painted (medians): → the response read and decoded, → the next frame painted ("appell:compute-to-paint");`);
    console.log(`bytes: the /energy response body (resource timing encodedBodySize / decodedBodySize).`);
    console.log(`total ${((Date.now() - started) / 1000).toFixed(1)} s`);
  } finally {
    await browser?.close();
    await server.stop();
  }
}

main().catch((err) => {
  console.error(`bench_browser: ${err.stack ?? err}`);
  process.exit(1);
});

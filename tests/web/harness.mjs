// Shared by the browser tests: the real `appell serve` on a free port, and headless Debian
// Chromium driven by playwright-core (from web/node_modules).
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import { mkdtempSync, rmSync, existsSync } from 'node:fs';
import { tmpdir } from 'node:os';
import net from 'node:net';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { before, after } from 'node:test';

export const REPO = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
export const WEB = path.join(REPO, 'web');
export const BINARY = process.env.APPELL_BINARY || path.join(REPO, 'build/appell');
export const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';

const require = createRequire(path.join(WEB, 'package.json'));
export const { chromium } = require('playwright-core');
export const { PNG } = require('pngjs');

export const CHROMIUM_FLAGS = [
  '--no-sandbox',
  '--enable-unsafe-swiftshader',
  '--use-angle=swiftshader',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  '--no-first-run',
  '--disable-gpu-sandbox',
  // pinned for repeatable pixels: no font hinting differences, no smooth-scroll animation
  '--font-render-hinting=none',
  '--disable-smooth-scrolling',
  '--force-color-profile=srgb',
];

export function freePort() {
  return new Promise((resolve, reject) => {
    const srv = net.createServer();
    srv.unref();
    srv.on('error', reject);
    srv.listen(0, '127.0.0.1', () => {
      const { port } = srv.address();
      srv.close(() => resolve(port));
    });
  });
}

// Starts `appell serve --port P --web web/`; resolves once /api/v1/health answers.
export async function startServer() {
  if (!existsSync(BINARY)) throw new Error(`no appell binary at ${BINARY} (set APPELL_BINARY)`);
  if (!existsSync(path.join(WEB, 'node_modules/three'))) throw new Error('web/node_modules is missing: run `npm ci` in web/ (scripts/setup.sh does)');
  const port = await freePort();
  const proc = spawn(BINARY, ['serve', '--port', String(port), '--web', WEB, '--quiet'], { stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  proc.stdout.on('data', (d) => (log += d));
  proc.stderr.on('data', (d) => (log += d));
  const url = `http://127.0.0.1:${port}/`;
  const deadline = Date.now() + 15000;
  for (;;) {
    if (proc.exitCode != null) throw new Error(`appell serve exited (${proc.exitCode}): ${log}`);
    try {
      const res = await fetch(url + 'api/v1/health');
      if (res.ok) break;
    } catch {}
    if (Date.now() > deadline) {
      proc.kill('SIGTERM');
      throw new Error(`appell serve did not answer on ${url}: ${log}`);
    }
    await new Promise((r) => setTimeout(r, 50));
  }
  return {
    url,
    port,
    log: () => log,
    async stop() {
      if (proc.exitCode != null) return;
      const exited = new Promise((r) => proc.once('exit', r));
      proc.kill('SIGTERM');
      const timer = setTimeout(() => proc.kill('SIGKILL'), 5000);
      await exited;
      clearTimeout(timer);
    },
  };
}

// A fresh profile, pinned viewport and device scale factor.
export async function startBrowser({ width = 1280, height = 800 } = {}) {
  const profile = mkdtempSync(path.join(tmpdir(), 'appell-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    args: CHROMIUM_FLAGS,
    viewport: { width, height },
    deviceScaleFactor: 1,
    colorScheme: 'light',
    reducedMotion: 'reduce',
    locale: 'en-US',
    timezoneId: 'UTC',
  });
  return {
    context,
    async close() {
      await context.close();
      rmSync(profile, { recursive: true, force: true });
    },
  };
}

// A page that records console errors, page errors, failed requests and HTTP errors.
export async function openPage(context, url) {
  const page = await context.newPage();
  page.setDefaultTimeout(90000); // a loaded 2-core machine (ctest -j2) is slow to compile WebGL shaders
  const problems = [];
  page.on('console', (m) => {
    if (m.type() === 'error') problems.push(`console: ${m.text()}`);
  });
  page.on('pageerror', (e) => problems.push(`pageerror: ${e.message}`));
  page.on('requestfailed', (r) => problems.push(`requestfailed: ${r.url()} ${r.failure()?.errorText}`));
  page.on('response', (r) => {
    if (r.status() >= 400) problems.push(`http ${r.status()}: ${r.url()}`);
  });
  if (url) await page.goto(url);
  return { page, problems };
}

// Waits until the app has loaded its model and finished computing.
export async function idle(page) {
  await page.waitForFunction(() => window.appell?.state?.ready === true, null, { timeout: 60000 });
  await page.evaluate(() => window.appell.idle());
}

export async function postEnergy(server, request) {
  const res = await fetch(server.url + 'api/v1/energy', {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(request),
  });
  return { status: res.status, body: await res.json() };
}

// Starts the server and the browser before a test file's tests and stops them after; the
// returned object's `server` and `browser` are set once the `before` hook has run.
export function liveServerAndBrowser(viewport = { width: 1280, height: 800 }) {
  const live = {};
  before(async () => {
    live.server = await startServer();
    live.browser = await startBrowser(viewport);
  });
  after(async () => {
    await live.browser?.close();
    await live.server?.stop();
  });
  return live;
}

// Packages that npm has as CommonJS only (@foxglove/rosmsg, @foxglove/rosmsg2-serialization,
// @foxglove/cdr, lz4js), loaded without a bundler: their files, served as they are under
// /vendor/, are fetched with every file they require() (relative paths, and the bare names
// `packages` maps to an entry URL), then run with a require() of their own, as Node runs them.
const loaded = new Map(); // absolute URL -> Promise of the module's exports (shared by every caller)

const REQUIRE = /\brequire\(\s*(['"])([^'"]+)\1\s*\)/g;

function resolve(specifier, from, packages) {
  if (specifier.startsWith('./') || specifier.startsWith('../')) {
    const url = new URL(specifier, from);
    if (!/\.[cm]?js$/.test(url.pathname)) url.pathname += '.js';
    return url.href;
  }
  const entry = packages[specifier];
  if (!entry) throw new Error(`${from} requires "${specifier}", which is not one of the packages served`);
  return new URL(entry, document.baseURI).href;
}

// Every file of the graph from `url`, fetched: url -> source text.
async function fetchGraph(url, packages, sources) {
  if (sources.has(url)) return;
  sources.set(url, null);
  const res = await fetch(url);
  if (!res.ok) throw new Error(`cannot load ${url} (HTTP ${res.status})`);
  const text = await res.text();
  sources.set(url, text);
  const wanted = [...text.matchAll(REQUIRE)].map((m) => resolve(m[2], url, packages));
  await Promise.all(wanted.map((u) => fetchGraph(u, packages, sources)));
}

function run(url, sources, packages, cache) {
  if (cache.has(url)) return cache.get(url).exports;
  const module = { exports: {} };
  cache.set(url, module);
  const require = (specifier) => run(resolve(specifier, url, packages), sources, packages, cache);
  // eslint-disable-next-line no-new-func
  const body = new Function('exports', 'require', 'module', '__filename', '__dirname', `${sources.get(url)}\n//# sourceURL=${url}`);
  body.call(module.exports, module.exports, require, module, new URL(url).pathname, new URL('.', url).pathname);
  return module.exports;
}

// The exports of the CommonJS module at `entry` (a URL, relative to the page).
export function requireCommonJs(entry, { packages = {} } = {}) {
  const url = new URL(entry, document.baseURI).href;
  if (!loaded.has(url)) {
    const sources = new Map();
    loaded.set(
      url,
      fetchGraph(url, packages, sources).then(() => run(url, sources, packages, new Map())),
    );
    loaded.get(url).catch(() => loaded.delete(url));
  }
  return loaded.get(url);
}

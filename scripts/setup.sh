#!/usr/bin/env bash
# Installs the Debian packages Appell needs (only those missing) and builds it into build/.
# Safe to run again: a second run installs nothing and rebuilds only what changed.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  cmake g++ make pkg-config
  libeigen3-dev                      # engine
  libboost-dev                       # Boost.Odeint (header-only): simulations
  libnlopt-cxx-dev                   # NLopt: motion design (SLSQP, L-BFGS)
  libyaml-cpp-dev                    # ROS messages as YAML
  liburdfdom-dev libtinyxml2-dev libconsole-bridge-dev  # URDF models
  nlohmann-json3-dev libcpp-httplib-dev                 # JSON API and HTTP server
  libassimp-dev libosmesa6-dev libpng-dev               # meshes and off-screen renders
  libgtest-dev libbenchmark-dev wrk                     # tests and benchmarks (wrk: scripts/bench_server.sh)
  liborocos-kdl-dev libkdl-parser-dev                   # third-party reference in tests
  chromium                                              # browser tests of web/ (tests/web)
  nginx                                                 # deploy/nginx.conf and its test
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get -o DPkg::Lock::Timeout=600 update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${missing[@]}"
fi

# The front end's npm packages (three, uplot, cbor-x; playwright-core and pngjs for its tests), as
# pinned in web/package-lock.json; again only when the lock file changed.
if command -v npm >/dev/null; then
  if [ ! -f web/node_modules/.package-lock.json ] || [ web/package-lock.json -nt web/node_modules/.package-lock.json ]; then
    echo "setup: npm ci in web/"
    (cd web && npm ci --omit=optional --no-audit --no-fund --loglevel=error)  # cbor-x's native helper is optional: the page decodes in JS
  fi
else
  echo "setup: npm not found: web/ and its browser tests need Node.js >= 20 with npm" >&2
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"

#!/usr/bin/env bash
# Installs the Debian packages Appell needs (only those missing) and builds it into build/.
# Safe to run again: a second run installs nothing and rebuilds only what changed.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  cmake g++ make pkg-config
  libeigen3-dev                      # engine
  liburdfdom-dev libtinyxml2-dev libconsole-bridge-dev  # URDF models
  nlohmann-json3-dev libcpp-httplib-dev                 # JSON API and HTTP server
  libassimp-dev libosmesa6-dev libpng-dev               # meshes and off-screen renders
  libgtest-dev libbenchmark-dev                         # tests and benchmarks
  liborocos-kdl-dev libkdl-parser-dev                   # third-party reference in tests
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"

#!/usr/bin/env bash
# Throughput of `appell serve` under wrk: POST /api/v1/energy with a single-state request
# (planar_2r, one instant) on keep-alive connections. Builds nothing: run scripts/setup.sh first.
#
#   scripts/bench_server.sh [--binary PATH] [--duration S] [--threads N] [--connections N] [-- SERVE FLAGS…]
#
# Defaults: build/appell (or $APPELL_BINARY), 10 s, 2 wrk threads, 32 connections; the server
# runs with --quiet (no access log) and its defaults unless flags after -- say
# otherwise (e.g. -- --threads 4). Prints wrk's requests/s and latency percentiles, and the
# server's CPU time per request.
#
# Each open connection has a server thread of its own; --threads caps the requests computed at once.
set -euo pipefail
cd "$(dirname "$0")/.."

binary="${APPELL_BINARY:-build/appell}"
duration=10
threads=2
connections=32
serve_flags=()
while (($#)); do
  case "$1" in
    --binary) binary="${2:?--binary needs a path}"; shift 2 ;;
    --duration) duration="${2:?--duration needs seconds}"; shift 2 ;;
    --threads) threads="${2:?--threads needs a number}"; shift 2 ;;
    --connections) connections="${2:?--connections needs a number}"; shift 2 ;;
    --) shift; serve_flags=("$@"); break ;;
    -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "bench_server: unknown argument \"$1\" (see --help)" >&2; exit 2 ;;
  esac
done
for n in "$duration" "$threads" "$connections"; do
  [[ "$n" =~ ^[1-9][0-9]*$ ]] || { echo "bench_server: expected a positive integer, got \"$n\"" >&2; exit 2; }
done
[ -x "$binary" ] || { echo "bench_server: no executable at \"$binary\" (build it with scripts/setup.sh, or pass --binary)" >&2; exit 2; }
command -v wrk >/dev/null || { echo "bench_server: wrk not found (apt-get install wrk)" >&2; exit 2; }
command -v curl >/dev/null || { echo "bench_server: curl not found (apt-get install curl)" >&2; exit 2; }

work="$(mktemp -d)"
server_pid=""
stop_server() {
  if [ -n "$server_pid" ] && kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid" 2>/dev/null || true
    wait "$server_pid" 2>/dev/null || true
  fi
  rm -rf "$work"
}
trap stop_server EXIT
trap 'exit 130' INT TERM

# Port 0: the server picks a free loopback port and prints its URL.
"$binary" serve --host 127.0.0.1 --port 0 --quiet "${serve_flags[@]}" 2>"$work/serve.log" &
server_pid=$!
url=""
for _ in $(seq 1 200); do
  url="$(sed -n 's|^appell: serving \(http://[^ ]*/\)$|\1|p' "$work/serve.log")"
  [ -n "$url" ] && curl -fsS -o /dev/null "${url}api/v1/health" 2>/dev/null && break
  kill -0 "$server_pid" 2>/dev/null || { echo "bench_server: the server exited:" >&2; cat "$work/serve.log" >&2; exit 1; }
  url=""
  sleep 0.05
done
[ -n "$url" ] || { echo "bench_server: no healthy server after 10 s:" >&2; cat "$work/serve.log" >&2; exit 1; }

body='{"model": "planar_2r", "trajectory": {"type": "state", "q": [0.3, -0.5], "qd": [1, 0.5], "qdd": [0.2, -0.1]}}'
status="$(curl -sS -o "$work/response.json" -w '%{http_code}' -H 'Content-Type: application/json' --data-binary "$body" "${url}api/v1/energy")"
[ "$status" = 200 ] || { echo "bench_server: the request gets HTTP $status:" >&2; cat "$work/response.json" >&2; exit 1; }

cat >"$work/energy.lua" <<EOF
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
wrk.body = '$body'
EOF

# wrk prints "Non-2xx or 3xx responses: N" when some request failed.
# The server's CPU time (user + system, clock ticks) so far.
server_cpu_ticks() { awk '{print $14 + $15}' "/proc/$server_pid/stat"; }

echo "appell serve at $url (flags: --quiet ${serve_flags[*]}); wrk -t$threads -c$connections -d${duration}s, body: $body"
ticks_before="$(server_cpu_ticks)"
wrk -t"$threads" -c"$connections" -d"${duration}s" --latency -s "$work/energy.lua" "${url}api/v1/energy" | tee "$work/wrk.txt"
ticks_after="$(server_cpu_ticks)"
# The server's CPU per request: a figure that other load on the machine changes less than requests/s.
requests="$(sed -n 's/^ *\([0-9][0-9]*\) requests in.*/\1/p' "$work/wrk.txt")"
if [ -n "$requests" ] && [ "$requests" -gt 0 ]; then
  awk -v t=$((ticks_after - ticks_before)) -v hz="$(getconf CLK_TCK)" -v n="$requests" -v s="$duration" \
    'BEGIN { printf "server CPU: %.1f us per request, %.2f cores busy on average\n", t / hz / n * 1e6, t / hz / s }'
fi

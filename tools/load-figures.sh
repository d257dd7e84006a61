#!/usr/bin/env bash
# The README's load figures: guffd with N sample soldiers ticking at 30 Hz on 2 threads, driven by
# `guff load` on the same machine (loopback). Release build. Usage:
#   tools/load-figures.sh [BUILD_DIR] [REPS]
# Prints one JSON summary per run (guff load --json) with a label; quote the medians.
set -euo pipefail
build=${1:-build/release}
reps=${2:-5}
bin="$build/bin"
port=7870
log=$(mktemp)
start_server() {  # soldiers
  "$bin/guffd" --listen 127.0.0.1:$port --demo --demo-soldiers "$1" --tick-rate 30 --threads 2 >"$log" 2>&1 &
  server=$!
  for _ in $(seq 1 120); do grep -q "listening on" "$log" && return 0; sleep 0.5; done
  echo "guffd did not start" >&2; cat "$log" >&2; exit 1
}
stop_server() { kill "$server"; wait "$server" 2>/dev/null || true; }
run() {  # label, guff load args...
  local label=$1; shift
  printf '%s ' "$label"
  "$bin/guff" load --server 127.0.0.1:$port --json "$@" || true  # a run with errors still reports
}

# The target: 10,000 characters at 30 Hz, 100 clients x 50 characters at 30 fps, quantized joints.
start_server 10000
sleep 2  # let the spawn settle
for r in $(seq 1 "$reps"); do run "target/$r" --clients 100 --watch 50 --fps 30 --seconds 10 --format quantized; done
# Headroom: more clients at the same world.
for c in 150 200; do run "clients-$c" --clients "$c" --watch 50 --fps 30 --seconds 10 --format quantized; done
stop_server

# Bytes per character-frame per format (a small load; the size does not depend on it).
start_server 200
for f in none local model quantized vertices vertices16; do
  run "format-$f" --clients 2 --watch 4 --fps 30 --seconds 3 --format "$f"
done
stop_server
rm -f "$log"

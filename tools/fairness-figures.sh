#!/usr/bin/env bash
# The fairness scenario's figures (issue 11), on this machine over loopback, Release build:
# guffd with 2,000 sample soldiers at 30 Hz on 2 threads, and at once
#   * the abusive client: every character's skinned vertices (16-bit) at 120 fps -- refused up
#     front (RESOURCE_EXHAUSTED, the skinned-vertex limit); its message is printed;
#   * a greedy client: 250 characters' float32 vertices at 120 fps (the most the limits allow one
#     stream, ~14 MB a frame), counted, not decoded (guff load --count-only);
#   * two loops of `guff snapshot -o` (the binary snapshot, 13 MB, through DownloadSnapshot);
#   * the healthy client: 50 characters in quantized joints at 30 fps (guff load --json), REPS runs
#     of 10 s: its fps, drops and frame latency are the figures (target >= 29.5 fps, p99 <= one
#     tick + 5 ms = 38.3 ms).
# Usage: tools/fairness-figures.sh [BUILD_DIR] [REPS]
set -euo pipefail
build=${1:-build/release}
reps=${2:-5}
bin="$build/bin"
work=$(mktemp -d)
# shellcheck source=lib/guffd.sh
source "$(dirname "$0")/lib/guffd.sh"
start_guffd "$bin" --demo --demo-soldiers 2000 --tick-rate 30 --threads 2 --http off
sleep 2

printf 'abusive '
if "$bin/guff" watch --server $addr --format vertices16 --fps 120 --seconds 2 --json >/dev/null 2>"$work/abusive.err"; then
  echo "was served (expected RESOURCE_EXHAUSTED)"
else
  tail -1 "$work/abusive.err"
fi

"$bin/guff" load --server $addr --clients 1 --watch 250 --fps 120 --format vertices --count-only \
  --seconds $((reps * 12 + 10)) --json >"$work/greedy.json" 2>&1 &
pids+=($!)
for i in 1 2; do
  (while true; do "$bin/guff" snapshot --server $addr -o "$work/loop$i.snap" >/dev/null 2>&1 || true; done) &
  pids+=($!)
done
sleep 2
for r in $(seq 1 "$reps"); do
  printf 'healthy/%s ' "$r"
  "$bin/guff" load --server $addr --clients 1 --watch 50 --fps 30 --seconds 10 --format quantized --json || true
done
for p in "${pids[@]:1}"; do kill "$p" 2>/dev/null || true; done
printf 'greedy '
wait "${pids[0]}" 2>/dev/null || true  # it ends by itself after its --seconds
cat "$work/greedy.json"
printf 'snapshots written by guffd: '
grep -c "binary snapshot for" "$work/guffd.log" || true

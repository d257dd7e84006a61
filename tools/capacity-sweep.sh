#!/usr/bin/env bash
# Capacity sweep: guffd with C sample soldiers (--demo --demo-soldiers C) at a tick rate, driven
# by `guff load --event-latency` on the same machine (loopback) for every combination of
# characters x clients x fps x format; one JSON object per run (the load's summary, the run's
# settings and the machine's load average when it started) into OUT.json, then
# tools/capacity_report.py turns it into OUT.csv, OUT.md (a Markdown table) and an SVG plot.
#
# Usage: tools/capacity-sweep.sh [options]
#   --build DIR        build with bin/guffd and bin/guff (default build/release)
#   --characters LIST  world sizes (default "1000 10000")
#   --clients LIST     concurrent streams (default "25 100")
#   --fps LIST         frames per second per client (default "30")
#   --formats LIST     pose formats: none local model quantized vertices vertices16 (default "quantized")
#   --watch K          characters each client watches (default 50)
#   --seconds S        measured window per run (default 3)
#   --tick-rate HZ     guffd --tick-rate (default 30)
#   --threads N        guffd --threads (default 2)
#   --out PREFIX       OUT.json, OUT.csv, OUT.md (default build/capacity/capacity)
#   --svg FILE         the plot (default docs/figures/capacity.svg)
# The defaults (4 runs of 3 s) finish in about a minute; give longer lists for a larger sweep.
# guffd runs without admission by cost (--tick-budget-share 0): the sweep measures what happens
# past the budget, and the probe's spawns must not be refused there.
set -euo pipefail
build=build/release
characters="1000 10000"
clients="25 100"
fps_list="30"
formats="quantized"
watch=50
seconds=3
tick_rate=30
threads=2
out=build/capacity/capacity
svg=docs/figures/capacity.svg
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build=$2 ;;
    --characters) characters=$2 ;;
    --clients) clients=$2 ;;
    --fps) fps_list=$2 ;;
    --formats) formats=$2 ;;
    --watch) watch=$2 ;;
    --seconds) seconds=$2 ;;
    --tick-rate) tick_rate=$2 ;;
    --threads) threads=$2 ;;
    --out) out=$2 ;;
    --svg) svg=$2 ;;
    -h | --help) sed -n '2,21p' "$0"; exit 0 ;;
    *) echo "capacity-sweep: unknown option $1 (--help lists them)" >&2; exit 2 ;;
  esac
  shift 2
done
bin="$build/bin"
for b in guffd guff; do
  [ -x "$bin/$b" ] || { echo "capacity-sweep: no $bin/$b (build the release preset first)" >&2; exit 1; }
done
mkdir -p "$(dirname "$out")"
log=$(mktemp)
server=
cleanup() {
  if [ -n "$server" ]; then kill "$server" 2>/dev/null || true; wait "$server" 2>/dev/null || true; fi
  rm -f "$log"
}
trap cleanup EXIT

start_server() {  # soldiers
  : >"$log"
  "$bin/guffd" --listen 127.0.0.1:0 --demo --demo-soldiers "$1" --tick-rate "$tick_rate" --threads "$threads" \
    --max-characters 1048575 --tick-budget-share 0 >"$log" 2>&1 &
  server=$!
  for _ in $(seq 1 240); do
    port=$(sed -n 's/^listening on .*:\([0-9][0-9]*\)$/\1/p' "$log" | head -1)
    [ -n "$port" ] && return 0
    kill -0 "$server" 2>/dev/null || break
    sleep 0.25
  done
  echo "capacity-sweep: guffd did not start" >&2
  cat "$log" >&2
  exit 1
}
stop_server() {
  kill "$server"
  wait "$server" 2>/dev/null || true
  server=
}

runs=()
for n in $characters; do
  start_server "$n"
  sleep 1  # the demo's spawn settles, the cost estimate warms up
  for c in $clients; do
    for f in $fps_list; do
      for fmt in $formats; do
        load1=$(cut -d' ' -f1 /proc/loadavg)
        echo "capacity-sweep: $n characters, $c clients x $watch, $f fps, $fmt (load average $load1)" >&2
        result=$("$bin/guff" load --server "127.0.0.1:$port" --json --event-latency --clients "$c" --watch "$watch" \
          --fps "$f" --format "$fmt" --seconds "$seconds" 2>>"$log.err") || true  # a run with errors still reports
        [ -n "$result" ] || { echo "capacity-sweep: the run reported nothing" >&2; continue; }
        runs+=("{\"world_characters\": $n, \"tick_rate\": $tick_rate, \"threads\": $threads, \"load_average\": $load1, \"load\": $result}")
      done
    done
  done
  stop_server
done
rm -f "$log.err"
{
  echo "["
  for i in "${!runs[@]}"; do
    sep=","
    [ "$i" -eq $((${#runs[@]} - 1)) ] && sep=""
    echo "  ${runs[$i]}$sep"
  done
  echo "]"
} >"$out.json"
echo "capacity-sweep: ${#runs[@]} runs in $out.json" >&2
python3 "$(dirname "$0")/capacity_report.py" "$out.json" --csv "$out.csv" --md "$out.md" --svg "$svg"

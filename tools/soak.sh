#!/usr/bin/env bash
# Soak test (not part of the suite): guffd under the 100-client load for a long time, with
# spawn/despawn churn, commands, streams that open and vanish, and periodic snapshots. Prints one
# line per minute: server RSS, late ticks (that minute), the load's drops and slowest client's fps,
# errors (load streams and churn commands that failed that minute), snapshots written so far, the
# server's tick figures; RSS should be flat after the warm-up. Release build. Usage:
#   tools/soak.sh [--minutes M] [--soldiers N] [--clients C] [--build DIR]
# Defaults: 60 minutes, 2,000 demo soldiers at 30 Hz on 2 threads, 100 clients x 50 characters at
# 30 fps in quantized joints, a snapshot every 30 s. docs/network.md "Soak" has figures.
set -euo pipefail
minutes=60 soldiers=2000 clients=100 build=build/release
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes) minutes=$2; shift 2 ;;
    --soldiers) soldiers=$2; shift 2 ;;
    --clients) clients=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    *) echo "usage: tools/soak.sh [--minutes M] [--soldiers N] [--clients C] [--build DIR]" >&2; exit 2 ;;
  esac
done
bin="$build/bin"
work=$(mktemp -d)
log="$work/guffd.log"
errors="$work/errors"   # one line per failed churn command or stream
: >"$errors"

# shellcheck source=lib/guffd.sh
source "$(dirname "$0")/lib/guffd.sh"
start_guffd "$bin" --demo --demo-soldiers "$soldiers" --tick-rate 30 --threads 2 \
  --snapshot-out "$work/soak.snap" --snapshot-every 30
g() { local cmd=$1; shift; "$bin/guff" "$cmd" --server "$addr" "$@"; }

# Churn: spawn, command, damage and despawn characters, one after another, all the time.
(
  while :; do
    id=$(g spawn --x $((RANDOM % 4000)) --y $((RANDOM % 4000)) --state patrol 2>/dev/null) || { echo spawn >>"$errors"; continue; }
    g event "$id" detect >/dev/null 2>&1 || echo event >>"$errors"
    g event "$id" --state attack >/dev/null 2>&1 || echo force_state >>"$errors"
    g event "$id" --damage 1 >/dev/null 2>&1 || echo damage >>"$errors"
    g despawn "$id" >/dev/null 2>&1 || echo despawn >>"$errors"
  done
) &
pids+=($!)
# Streams that open and vanish: watchers killed (SIGKILL: no goodbye) after 1-3 s.
(
  while :; do
    timeout -s KILL $((1 + RANDOM % 3)) "$bin/guff" watch --server "$addr" --json --fps 30 --format quantized \
      >/dev/null 2>&1 || true
  done
) 2>/dev/null &  # bash's "Killed" notices
pids+=($!)

rss() { awk '/VmRSS/ {print $2}' "/proc/$server/status"; }
last_late=0 last_churn=0
printf '%-6s %10s %10s %8s %7s %9s %9s %9s %10s\n' minute rss_kib late_ticks drops errors snapshots world_ms \
  fan_out_ms client_fps
for m in $(seq 1 "$minutes"); do
  # The 100-client load, one minute at a time (each run reconnects every stream).
  out=$("$bin/guff" load --server "$addr" --clients "$clients" --watch 50 --fps 30 --seconds 55 \
    --format quantized --json 2>>"$work/load.err" || true)
  sleep 1
  json() { sed -n "s/.*\"$1\": \([0-9.]*\).*/\1/p" <<<"$out" | head -1; }
  late=$(sed -n 's/.*"late_ticks": \([0-9]*\).*/\1/p' <<<"$out")
  fps=$(sed -n 's/.*"client_fps": {"min": \([0-9.]*\).*/\1/p' <<<"$out")
  drops=$(json drops)
  load_errors=$(json errors)
  churn=$(wc -l <"$errors")
  churn_errors=$((churn - last_churn))
  last_churn=$churn
  late_now=${late:-0}
  late=$((late_now - last_late))
  last_late=$late_now
  snaps=$(grep -c "snapshot of tick" "$log" || true)
  world=$(json world_ms)
  fan=$(json fan_out_ms)
  printf '%-6s %10s %10s %8s %7s %9s %9s %9s %10s\n' "$m" "$(rss)" "${late:-?}" "${drops:-?}" \
    "$(( ${load_errors:-0} + churn_errors ))" "$snaps" "${world:-?}" "${fan:-?}" "${fps:-?}"
done
kill -0 "$server" || { echo "guffd died" >&2; tail -20 "$log" >&2; exit 1; }
grep -E "error|periodic snapshot" "$log" | grep -v "snapshot of tick" | tail -5 || true

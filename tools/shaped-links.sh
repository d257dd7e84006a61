#!/usr/bin/env bash
# Shaped links (issue 12 item 4, bandwidth part): guffd in a network namespace of its own, reached
# over a veth pair whose two ends are each shaped with `tc tbf` to RATE (this kernel has no netem),
# and one `guff load` client watching 50 soldiers at 30 fps over it, per format. Prints one table
# row per rate and format: the client's median fps, p99 latency, bytes/s and kbit/s, the
# characters deferred per frame, and the pose step (joint formats: `guff load`'s pose_step, how far
# a character's shown pose jumps at each record: the largest joint distance in the world between
# a record and the character's previous one, world units; the soldier is about 72 tall), and the
# pose error at display time (joint formats and state: `guff load --reference`'s pose_error.display, each
# shown character's largest joint distance from the pose a perfect client of the same rate shows
# at that moment, measured against a second stream over an unshaped veth pair to the same guffd).
# A format written F+budget also sets a bandwidth budget (`--max-kbps`) of 85 % of the link's rate
# (docs/network.md "Bandwidth budget").
#
# --delay-ms D [--jitter-ms J] [--stall-every S --stall-ms T] puts tools/delay-relay.py between
# the client and the link: each way D +- J ms more (a round trip of 2 D), and stalls of T ms every
# S seconds.
#
#   sudo tools/shaped-links.sh [BIN_DIR] [--rates "10mbit 2mbit 1mbit 500kbit"]
#                              [--formats "quantized delta delta+budget"] [--seconds S] [--check]
#                              [--delay-ms D] [--jitter-ms J] [--stall-every S] [--stall-ms T]
#
# --check (ctest ShapedLinks.DeltaFitsTwoMegabits): exits 1 unless at 2 Mbit/s delta keeps >= 28
# fps and quantized (4.2 Mbit/s of demand) falls to <= 22 fps, and at 0.5 Mbit/s delta with a
# budget of 425 kbit/s keeps >= 28 fps within 5 % of its budget. With --delay-ms, --check runs that
# budgeted pair behind the relay only and also asserts that p99 latency >= the delay. Needs root (ip netns, tc);
# without it prints why and exits 77 (ctest's SKIP_RETURN_CODE).
set -euo pipefail
bin=build/release/bin
if [ $# -gt 0 ] && [[ "$1" != --* ]]; then
  bin=$1
  shift
fi
rates="10mbit 2mbit 1mbit 500kbit"
formats="quantized delta"
seconds=5
check=0
delay_ms=0
jitter_ms=0
stall_every=0
stall_ms=0
while [ $# -gt 0 ]; do
  case "$1" in
    --rates) rates=$2; shift 2 ;;
    --formats) formats=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --delay-ms) delay_ms=$2; shift 2 ;;
    --jitter-ms) jitter_ms=$2; shift 2 ;;
    --stall-every) stall_every=$2; shift 2 ;;
    --stall-ms) stall_ms=$2; shift 2 ;;
    --check) check=1; rates="2mbit 500kbit"; formats="quantized delta delta+budget"; shift ;;
    *) echo "shaped-links: unknown argument $1" >&2; exit 2 ;;
  esac
done
if [ "$check" = 1 ] && [ "$delay_ms" != 0 ]; then  # the check behind the relay: that budgeted pair only
  rates="500kbit"
fi
if [ "$(id -u)" != 0 ] || ! command -v ip >/dev/null || ! command -v tc >/dev/null; then
  echo "shaped-links: SKIPPED: needs root with ip and tc (iproute2) to make a network namespace" >&2
  exit 77
fi
tag=g$$
ns=$tag
a=${tag}a
b=${tag}b
c=${tag}c  # the reference's unshaped pair
d=${tag}d
net=10.$(( ($$ >> 8) % 200 + 20 )).$(( $$ % 250 ))
refnet=10.$(( ($$ >> 8) % 200 + 20 )).$(( ($$ + 1) % 250 ))
work=$(mktemp -d)
server=
relay=
cleanup() {
  [ -n "$server" ] && kill "$server" 2>/dev/null || true
  [ -n "$relay" ] && kill "$relay" 2>/dev/null || true
  wait 2>/dev/null || true
  ip link del "$a" 2>/dev/null || true
  ip link del "$c" 2>/dev/null || true
  ip netns del "$ns" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
if ! ip netns add "$ns" 2>"$work/err"; then
  echo "shaped-links: SKIPPED: cannot make a network namespace here: $(cat "$work/err")" >&2
  exit 77
fi
ip netns exec "$ns" ip link set lo up
# veth_pair HOST_END NS_END NET: a veth pair, NET.1 on this side and NET.2 inside the namespace.
veth_pair() {
  ip link add "$1" type veth peer name "$2"
  ip link set "$2" netns "$ns"
  ip addr add "$3.1/24" dev "$1"
  ip link set "$1" up
  ip netns exec "$ns" ip addr add "$3.2/24" dev "$2"
  ip netns exec "$ns" ip link set "$2" up
}
veth_pair "$a" "$b" "$net"     # the shaped link
veth_pair "$c" "$d" "$refnet"  # --reference's unshaped path to the same guffd

ip netns exec "$ns" "$bin/guffd" --listen "0.0.0.0:7777" >"$work/guffd.out" 2>"$work/guffd.log" &
server=$!
for _ in $(seq 1 240); do grep -q "listening on" "$work/guffd.out" && break; sleep 0.5; done
grep -q "listening on" "$work/guffd.out" || { echo "guffd did not start" >&2; cat "$work/guffd.log" >&2; exit 1; }

target="$net.2:7777"
link_note=""
if [ "$delay_ms" != 0 ] || [ "$stall_ms" != 0 ]; then
  port=$(( 20000 + $$ % 20000 ))
  python3 "$(dirname "$0")/delay-relay.py" --listen "127.0.0.1:$port" --upstream "$net.2:7777" \
    --delay-ms "$delay_ms" --jitter-ms "$jitter_ms" --stall-every "$stall_every" --stall-ms "$stall_ms" \
    >"$work/relay.out" 2>"$work/relay.log" &
  relay=$!
  for _ in $(seq 1 40); do grep -q "listening on" "$work/relay.out" && break; sleep 0.25; done
  grep -q "listening on" "$work/relay.out" || { echo "delay-relay did not start" >&2; cat "$work/relay.log" >&2; exit 1; }
  target="127.0.0.1:$port"
  link_note=" +${delay_ms}±${jitter_ms} ms"
  [ "$stall_ms" != 0 ] && link_note="$link_note, ${stall_ms} ms stall/${stall_every} s"
fi

shape() {  # both directions: the client's egress on $a, the server's on $b
  local rate=$1
  for dev in "$a" "ns:$b"; do
    if [[ "$dev" == ns:* ]]; then
      ip netns exec "$ns" tc qdisc replace dev "${dev#ns:}" root tbf rate "$rate" burst 32kbit latency 200ms
    else
      tc qdisc replace dev "$dev" root tbf rate "$rate" burst 32kbit latency 200ms
    fi
  done
}

printf '| link | format | fps (median) | p99 latency ms | bytes/s | kbit/s | deferred per frame | pose step mean / p99 | pose error mean / p99 |\n|---|---|---|---|---|---|---|---|---|\n'
kbit_of() {  # 10mbit -> 10000, 500kbit -> 500
  case "$1" in
    *mbit) echo $(( ${1%mbit} * 1000 )) ;;
    *kbit) echo "${1%kbit}" ;;
    *) echo "shaped-links: rate $1: expected Nmbit or Nkbit" >&2; exit 2 ;;
  esac
}
status=0
for rate in $rates; do
  shape "$rate"
  for format in $formats; do
    if [ "$check" = 1 ]; then  # the pairs the check asserts, and no others
      case "$rate/$format" in
        2mbit/quantized | 2mbit/delta | 500kbit/delta+budget) ;;
        *) continue ;;
      esac
      [ "$delay_ms" != 0 ] && [ "$format" != delta+budget ] && continue
    fi
    budget=()
    if [[ "$format" == *+budget ]]; then
      budget=(--max-kbps $(( $(kbit_of "$rate") * 85 / 100 )))
    fi
    reference=()
    case "${format%+budget}" in local | model | quantized | delta | state) reference=(--reference "$refnet.2:7777") ;; esac
    "$bin/guff" load --any-host --server "$target" --clients 1 --characters 50 --watch 50 --fps 30 \
      --seconds "$seconds" --format "${format%+budget}" "${budget[@]}" "${reference[@]}" --json >"$work/load.json" 2>"$work/load.err" || true
    row=$(python3 - "$work/load.json" "$rate$link_note" "$format" <<'EOF'
import json, sys
try:
    r = json.load(open(sys.argv[1]))
except Exception:
    print(f"| {sys.argv[2]} | {sys.argv[3]} | failed | | | | | | |")
    sys.exit(0)
deferred = r.get('deferred_per_frame')
pe = r.get('pose_step')
pose = f"{pe['mean']:.2f} / {pe['p99']:.2f}" if pe else ''
de = (r.get('pose_error') or {}).get('display')
error = f"{de['mean']:.2f} / {de['p99']:.2f}" if de else ''
print(f"| {sys.argv[2]} | {sys.argv[3]} | {r['client_fps']['median']:.2f} | {r['latency_ms']['p99']:.1f} | "
      f"{r['bytes_per_second']:.0f} | {r['bytes_per_second'] * 8 / 1000:.0f} | "
      f"{'' if deferred is None else f'{deferred:.1f}'} | {pose} | {error} |")
EOF
)
    echo "$row"
    if [ "$check" = 1 ]; then
      fps=$(echo "$row" | awk -F'|' '{print $4}' | tr -d ' ')
      case "$format" in
        delta) python3 -c "import sys; sys.exit(0 if float('$fps' or 0) >= 28 else 1)" ||
                 { echo "delta at $rate: $fps fps (expected >= 28)" >&2; status=1; } ;;
        quantized) python3 -c "import sys; sys.exit(0 if float('$fps' or 99) <= 22 else 1)" ||
                     { echo "quantized at $rate: $fps fps (expected <= 22: it needs 4.2 Mbit/s)" >&2; status=1; } ;;
        delta+budget)  # unbudgeted, delta needs 0.9 Mbit/s and falls to ~12 fps here
          kbit=$(echo "$row" | awk -F'|' '{print $7}' | tr -d ' ')
          python3 -c "import sys; sys.exit(0 if float('$fps' or 0) >= 28 and float('$kbit' or 9e9) <= 425 * 1.05 else 1)" ||
            { echo "delta with a 425 kbit/s budget at $rate: $fps fps, $kbit kbit/s (expected >= 28 fps within the budget)" >&2
              status=1; }
          if [ "$delay_ms" != 0 ]; then  # the relay's delay is there (a lower bound: safe on a loaded machine)
            p99=$(echo "$row" | awk -F'|' '{print $5}' | tr -d ' ')
            python3 -c "import sys; sys.exit(0 if float('$p99' or 0) >= $delay_ms else 1)" ||
              { echo "behind the relay: p99 latency $p99 ms, expected >= the $delay_ms ms delay" >&2; status=1; }
          fi ;;
      esac
    fi
  done
done
exit $status

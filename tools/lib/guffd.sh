# Sourced by the measurement scripts (tools/soak.sh, tools/fairness-figures.sh): a guffd on a free
# loopback port, and everything they start stopped at exit. The script sets `work` (a temporary
# folder, removed at exit) before calling start_guffd, and adds the pids of its own background
# jobs to `pids`.
pids=()
server=
guffd_cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  if [ -n "$server" ]; then kill "$server" 2>/dev/null || true; fi
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap guffd_cleanup EXIT
# start_guffd BIN_DIR ARGS...: guffd --listen 127.0.0.1:0 ARGS, stdout in $work/guffd.out and the
# log in $work/guffd.log; sets `server` (its pid) and `addr` (HOST:PORT, from "listening on").
start_guffd() {
  local bin=$1
  shift
  "$bin/guffd" --listen 127.0.0.1:0 "$@" >"$work/guffd.out" 2>"$work/guffd.log" &
  server=$!
  for _ in $(seq 1 240); do grep -q "listening on" "$work/guffd.out" && break; sleep 0.5; done
  addr=$(sed -n 's/^listening on //p' "$work/guffd.out")
  [ -n "$addr" ] || { echo "guffd did not start" >&2; cat "$work/guffd.log" >&2; exit 1; }
}

#!/usr/bin/env bash
# The demo of the README: installs what the build needs, builds the release preset, starts
# `guffd --demo` (a dozen sample soldiers and a wandering enemy that shoots) on loopback with the
# browser viewer (at the gRPC port + 1), prints the viewer's URL and shows them live with
# `guff watch` until Ctrl-C (or for DEMO_SECONDS seconds). guffd stops with it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release
bin=build/release/bin
listen="${GUFF_DEMO_LISTEN:-127.0.0.1:7777}"
log=$(mktemp)
"$bin/guffd" --demo --listen "$listen" >"$log" 2>&1 &
guffd_pid=$!
trap 'kill -TERM "$guffd_pid" 2>/dev/null; wait "$guffd_pid" 2>/dev/null; rm -f "$log"' EXIT
for _ in $(seq 1 300); do
  grep -q "listening on" "$log" && break
  kill -0 "$guffd_pid" 2>/dev/null || { cat "$log"; echo "guffd did not start" >&2; exit 1; }
  sleep 0.1
done
grep -q "listening on" "$log" || { cat "$log"; echo "guffd did not start in 30 s" >&2; exit 1; }
cat "$log"
viewer=$(sed -n 's/^viewer at //p' "$log" | head -1)
watch_args=(--server "$listen")
if [ -n "$viewer" ]; then
  echo "== open the viewer in a browser: $viewer"
  watch_args+=(--note "viewer: $viewer  (open it in a browser: the same soldiers, drawn)")
fi
[ -n "${DEMO_SECONDS:-}" ] && watch_args+=(--seconds "$DEMO_SECONDS")
"$bin/guff" watch "${watch_args[@]}"

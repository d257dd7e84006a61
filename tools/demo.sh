#!/usr/bin/env bash
# The demo of the README: installs what the build needs, builds the release preset, writes the
# built-in sample soldier, inspects it and checks its character configuration (the networked
# demo replaces this once guffd exists).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release
bin=build/release/bin
"$bin/guff" sample build/release/sample --quiet
echo
"$bin/guff" inspect build/release/sample/soldier.md5mesh --anim build/release/sample/walk.md5anim --frames 0,6,12
echo
"$bin/guff" tune check build/release/sample/soldier.character.json

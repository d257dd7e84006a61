#!/usr/bin/env bash
# The test command of the README: installs what the build needs, builds a preset (default
# release) and runs its whole test suite with CTest.   usage: tools/test.sh [PRESET]
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
bash tools/install-deps.sh
cmake --preset "$preset"
cmake --build --preset "$preset"
ctest --preset "$preset" -j "$(nproc)"

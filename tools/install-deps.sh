#!/usr/bin/env bash
# Installs every Debian 12 package Guff's build, tests, fuzzers and benchmarks need.
# Used by the README's quick start and by .ci/run. Safe to run again.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config git
  clang libclang-rt-14-dev            # libFuzzer targets and the sanitizer preset with clang
  libglm-dev                          # math
  libgtest-dev libgmock-dev           # unit and end-to-end tests
  libbenchmark-dev                    # bench/
  libprotobuf-dev protobuf-compiler   # proto/
  libgrpc++-dev protobuf-compiler-grpc
  libssl-dev                          # the viewer's https/wss (Asio over OpenSSL); guffd's token digests
  libboost-dev libboost-system-dev    # Boost.Asio and Beast (server)
  libspdlog-dev libfmt-dev            # guffd logs (levelled, rate-limited)
  libcli11-dev                        # the guff and guffd command lines
  clang-format                        # the format check
  openssl                             # the TLS tests make their certificates with the openssl CLI
  nodejs                              # tests/js: the JavaScript pose decoder against the golden vectors (v18 in Debian 12)
  chromium                            # tests/js/viewer_test.mjs: the browser viewer in headless Chromium (SwiftShader WebGL)
)
# npm bundles the viewer at build time (client/web); a Node.js from elsewhere may bring its own.
command -v npm >/dev/null 2>&1 || packages+=(npm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"

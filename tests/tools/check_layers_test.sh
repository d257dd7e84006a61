#!/usr/bin/env bash
# ctest check_layers_selftest: tools/check-layers.sh passes a small clean tree and fails, naming
# file:line, on each kind of violation planted in a copy of it.   usage: check_layers_test.sh CHECKER
set -euo pipefail
checker="${1:?usage: check_layers_test.sh path/to/check-layers.sh}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

put() {  # put TREE FILE LINES...: writes the lines to TREE/FILE
  local tree="$1" file="$2"; shift 2
  mkdir -p "$(dirname "$tree/$file")"
  printf '%s\n' "$@" > "$tree/$file"
}

clean="$work/clean"
put "$clean" proto/guff/v1/guff.proto 'syntax = "proto3";'
put "$clean" proto/guff/config/v1/character.proto 'syntax = "proto3";'
put "$clean" core/base/include/guff/base/math.h '#pragma once' '#include <glm/glm.hpp>'
put "$clean" core/base/src/math.cpp '#include "guff/base/math.h"'
put "$clean" core/md5/include/guff/md5/md5.h '#pragma once' '#include "guff/base/math.h"'
put "$clean" core/md5/src/lexer.h '#pragma once'
put "$clean" core/md5/src/parse.cpp '#include "lexer.h"' '#include "guff/md5/md5.h"'
put "$clean" core/runtime/include/guff/world/world.h '#pragma once' '#include <vector>' '#include "guff/md5/md5.h"'
put "$clean" core/runtime/src/jobs/kernels.h '#pragma once'
put "$clean" core/runtime/src/world/world.cpp '#include "guff/world/world.h"' '#include "jobs/kernels.h"'
put "$clean" core/authoring/include/guff/config/character.h '#pragma once' '#include "guff/config/v1/character.pb.h"' \
  '#include "guff/world/world.h"'
put "$clean" core/authoring/src/character.cpp '#include <google/protobuf/util/json_util.h>' '#include "guff/config/character.h"'
put "$clean" core/wire/include/guff/wire/pose_codec.h '#pragma once' '#include "guff/v1/guff.pb.h"' '#include "guff/world/world.h"'
put "$clean" core/wire/src/pose_codec.cpp '#include "guff/wire/pose_codec.h"'
put "$clean" client/lib/include/guff/client/connection.h '#pragma once' '#include <grpcpp/grpcpp.h>' \
  '#include "guff/v1/guff.grpc.pb.h"' '#include "guff/wire/pose_codec.h"'
put "$clean" client/lib/src/connection.cpp '#include "guff/client/connection.h"'

failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

if ! out="$(bash "$checker" "$clean" 2>&1)"; then
  fail "the clean tree fails:"; echo "$out"
fi

# expect_violation NAME FILE LINE CONTENT...: a copy of the clean tree with FILE replaced by the
# lines; the checker must exit 1 and report FILE:LINE.
expect_violation() {
  local name="$1" file="$2" line="$3"; shift 3
  local tree="$work/$name"
  cp -r "$clean" "$tree"
  put "$tree" "$file" "$@"
  local out rc=0
  out="$(bash "$checker" "$tree" 2>&1)" || rc=$?
  if [[ $rc -ne 1 ]]; then
    fail "$name: exit $rc, expected 1"; echo "$out"
  elif ! grep -qF "$file:$line:" <<<"$out"; then
    fail "$name: does not report $file:$line"; echo "$out"
  else
    echo "ok: $name -> $(grep -F "$file:$line:" <<<"$out" | head -n1)"
  fi
}

expect_violation base_includes_runtime core/base/include/guff/base/math.h 3 \
  '#pragma once' '#include <glm/glm.hpp>' '#include "guff/world/world.h"'
expect_violation md5_includes_config_proto core/md5/src/parse.cpp 2 \
  '#include "lexer.h"' '#include "guff/config/v1/character.pb.h"'
expect_violation runtime_includes_protobuf core/runtime/src/world/world.cpp 2 \
  '#include "guff/world/world.h"' '#include <google/protobuf/message.h>'
expect_violation runtime_header_includes_grpcpp core/runtime/include/guff/world/world.h 2 \
  '#pragma once' '#include <grpcpp/grpcpp.h>'
expect_violation runtime_includes_messages core/runtime/src/world/world.cpp 1 '#include "guff/v1/guff.pb.h"'
expect_violation wire_includes_stubs core/wire/src/pose_codec.cpp 2 \
  '#include "guff/wire/pose_codec.h"' '#include "guff/v1/guff.grpc.pb.h"'
expect_violation wire_includes_grpcpp core/wire/include/guff/wire/pose_codec.h 2 '#pragma once' '#include <grpcpp/grpcpp.h>'
expect_violation authoring_includes_grpc core/authoring/src/character.cpp 1 '#include <grpc/grpc.h>'
expect_violation authoring_includes_wire core/authoring/src/character.cpp 1 '#include "guff/wire/pose_codec.h"'
expect_violation wire_includes_authoring core/wire/src/pose_codec.cpp 1 '#include "guff/config/character.h"'
expect_violation runtime_includes_client core/runtime/src/world/world.cpp 1 '#include "guff/client/connection.h"'
expect_violation client_includes_authoring client/lib/src/connection.cpp 2 \
  '#include "guff/client/connection.h"' '#include "guff/config/character.h"'
expect_violation unknown_guff_header core/runtime/src/world/world.cpp 1 '#include "guff/world/nope.h"'
expect_violation unknown_generated_header core/wire/src/pose_codec.cpp 1 '#include "guff/v1/other.pb.h"'
expect_violation public_includes_private core/runtime/include/guff/world/world.h 2 '#pragma once' '#include "jobs/kernels.h"'
expect_violation private_of_another_layer core/runtime/src/world/world.cpp 1 '#include "lexer.h"'
expect_violation indented_include core/base/src/math.cpp 2 '#include "guff/base/math.h"' '  #  include "guff/md5/md5.h"'
expect_violation duplicate_public_header core/runtime/include/guff/base/math.h 1 '#pragma once'

if (( failures > 0 )); then
  echo "check_layers_selftest: $failures failure(s)"
  exit 1
fi
echo "check_layers_selftest: all cases pass"

#!/usr/bin/env bash
# Checks that every layer includes only headers of itself and of the layers it links (docs/design.md,
# "Layers"); prints each violation as file:line and exits 1 when there is any.
#   usage: tools/check-layers.sh [ROOT]        (ROOT: the repository, default this script's)
#
# A `#include "guff/…"` belongs to the layer whose include/ folder holds that header; generated
# headers belong to the proto libraries: guff/config/v1/*.pb.h -> proto_config, guff/v1/*.grpc.pb.h
# -> grpc, guff/v1/*.pb.h -> proto (each needs its .proto under proto/). Other quoted includes are
# private headers: only src/ files may use them, and they must be found in the same layer. System
# includes of Protobuf and gRPC are checked too (the header self-containment build cannot see
# those: they live in /usr/include, on every target's path). ctest runs this as check_layers.
set -euo pipefail
root="${1:-$(cd "$(dirname "$0")/.." && pwd)}"
root="${root%/}"

layers=(base md5 runtime authoring wire client)
declare -A dir=([base]=core/base [md5]=core/md5 [runtime]=core/runtime [authoring]=core/authoring
                [wire]=core/wire [client]=client/lib)
# What each layer may include: itself and what it links (CMake target_link_libraries).
# authoring and wire are siblings on runtime; guff::client sits on wire, not on authoring.
declare -A allowed=(
  [base]="base"
  [md5]="base md5"
  [runtime]="base md5 runtime"
  [authoring]="base md5 runtime authoring proto_config"
  [wire]="base md5 runtime wire proto"
  [client]="base md5 runtime wire proto grpc client"
)
# System headers each layer must not include (extended regex on the path inside <...>).
# base, md5 and runtime include neither Protobuf nor gRPC (nor Abseil, which both bring).
grpc_re='^(grpcpp|grpc\+\+|grpc)/'
rpc_re='^(google/protobuf|grpcpp|grpc\+\+|grpc|absl)/'
declare -A forbidden_system=([base]="$rpc_re" [md5]="$rpc_re" [runtime]="$rpc_re" [authoring]="$grpc_re"
                             [wire]="$grpc_re" [client]='')

violations=0
files=0
includes=0
report() {  # report FILE LINE MESSAGE
  echo "${1#"$root"/}:$2: $3"
  violations=$((violations + 1))
}

# Sets `owner` to the layer that owns public header $1 ("guff/…"), or "" when none does.
owner_of() {
  local h="$1" l stem="" lib=""
  owner=""
  for l in "${layers[@]}"; do
    if [[ -f "$root/${dir[$l]}/include/$h" ]]; then owner="$l"; return; fi
  done
  case "$h" in
    guff/config/v1/*.pb.h) stem="${h%.pb.h}"; lib=proto_config ;;
    guff/v1/*.grpc.pb.h) stem="${h%.grpc.pb.h}"; lib=grpc ;;
    guff/v1/*.pb.h) stem="${h%.pb.h}"; lib=proto ;;
  esac
  if [[ -n "$lib" && -f "$root/proto/$stem.proto" ]]; then owner="$lib"; fi
}

# One public header path must not exist in two layers: they install into one include/ folder.
declare -A first_owner=()
for l in "${layers[@]}"; do
  inc="$root/${dir[$l]}/include"
  [[ -d "$inc" ]] || continue
  while IFS= read -r -d '' f; do
    rel="${f#"$inc"/}"
    if [[ -n "${first_owner[$rel]:-}" ]]; then
      report "$f" 1 "public header $rel is also in ${first_owner[$rel]}: one include/ folder per installed path"
    else
      first_owner[$rel]="$l"
    fi
  done < <(find "$inc" -type f -print0 | sort -z)
done

for l in "${layers[@]}"; do
  base_dir="$root/${dir[$l]}"
  [[ -d "$base_dir" ]] || continue
  for part in include src; do
    [[ -d "$base_dir/$part" ]] || continue
    files=$((files + $(find "$base_dir/$part" -type f \( -name '*.h' -o -name '*.hpp' -o -name '*.inl' -o -name '*.cpp' \
                         -o -name '*.cc' \) | wc -l)))
    # One grep per folder: "FILE:LINE:#include <x>" or "FILE:LINE:#include "x"" (trailing comments ignored).
    while IFS= read -r hit; do
      f="${hit%%:*}"
      rest="${hit#*:}"
      line="${rest%%:*}"
      text="${rest#*:}"
      includes=$((includes + 1))
      if [[ "$text" =~ ^[[:space:]]*#[[:space:]]*include[[:space:]]*\<([^\>]+)\> ]]; then
        h="${BASH_REMATCH[1]}"
        re="${forbidden_system[$l]}"
        if [[ -n "$re" && "$h" =~ $re ]]; then
          case "$h" in
            google/protobuf/*) what=Protobuf ;;
            absl/*) what=Abseil ;;
            *) what=gRPC ;;
          esac
          report "$f" "$line" "$l includes <$h>: $l must not depend on $what"
        fi
      elif [[ "$text" =~ ^[[:space:]]*#[[:space:]]*include[[:space:]]*\"([^\"]+)\" ]]; then
        h="${BASH_REMATCH[1]}"
        if [[ "$h" == guff/* ]]; then
          owner_of "$h"
          if [[ -z "$owner" ]]; then
            report "$f" "$line" "\"$h\" is no layer's public header (nor a generated one with a .proto under proto/)"
          elif [[ " ${allowed[$l]} " != *" $owner "* ]]; then
            report "$f" "$line" "$l includes \"$h\" of $owner: $l may include only ${allowed[$l]}"
          fi
        elif [[ "$part" == include ]]; then
          report "$f" "$line" "public header includes \"$h\": public headers include only \"guff/…\" (private headers are not installed)"
        elif [[ ! -f "${f%/*}/$h" && ! -f "$base_dir/src/$h" ]]; then
          report "$f" "$line" "\"$h\" is not a private header of $l (not beside the file nor under ${dir[$l]}/src)"
        fi
      fi
    done < <(grep -rnE --include='*.h' --include='*.hpp' --include='*.inl' --include='*.cpp' --include='*.cc' \
               '^[[:space:]]*#[[:space:]]*include' "$base_dir/$part" | sort -t: -k1,1 -k2,2n || true)
  done
done

if (( violations > 0 )); then
  echo "check-layers: $violations violation(s) in $files files ($includes includes); layers: docs/design.md \"Layers\"" >&2
  exit 1
fi
echo "check-layers: $files files, $includes includes, no violations"

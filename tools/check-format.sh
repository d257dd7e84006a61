#!/usr/bin/env bash
# Checks (never rewrites) that the tracked C++ files match .clang-format; prints the files that
# differ and exits 1 when there are any.   usage: tools/check-format.sh [FILE...]
# Default: every tracked *.h, *.hpp, *.cpp, *.cc. The style is tuned for clang-format 14 (Debian 12);
# another version may format a few constructs differently. CLANG_FORMAT overrides the binary.
# To fix what it reports: clang-format -i FILE...
set -euo pipefail
cd "$(dirname "$0")/.."

cf="${CLANG_FORMAT:-}"
if [[ -z "$cf" ]]; then
  if command -v clang-format-14 >/dev/null 2>&1; then cf=clang-format-14; else cf=clang-format; fi
fi
if ! command -v "$cf" >/dev/null 2>&1; then
  echo "check-format: $cf not found (apt-get install clang-format)" >&2
  exit 2
fi
version="$("$cf" --version)"
if [[ "$version" != *"version 14."* ]]; then
  echo "check-format: warning: .clang-format is tuned for clang-format 14, this is: $version" >&2
fi

if (( $# > 0 )); then
  files=("$@")
else
  mapfile -t files < <(git ls-files -- '*.h' '*.hpp' '*.cpp' '*.cc')
fi
if (( ${#files[@]} == 0 )); then
  echo "check-format: no files" >&2
  exit 2
fi

# One clang-format for all files; with --dry-run --Werror each difference is reported as
# "FILE:LINE:COL: error: code should be clang-formatted".
out="$("$cf" --style=file --dry-run --Werror "${files[@]}" 2>&1)" && rc=0 || rc=$?
mapfile -t bad < <(sed -n 's/^\(.*\):[0-9]*:[0-9]*: error: code should be clang-formatted.*/\1/p' <<<"$out" | sort -u)
if (( ${#bad[@]} > 0 )); then
  printf '%s\n' "${bad[@]}"
  echo "check-format: ${#bad[@]} of ${#files[@]} files differ from .clang-format (fix: $cf -i FILE...)" >&2
  exit 1
fi
if (( rc != 0 )); then  # clang-format failed for another reason (bad .clang-format, unreadable file)
  echo "$out" >&2
  exit 2
fi
echo "check-format: ${#files[@]} files match .clang-format"

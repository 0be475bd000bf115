#!/usr/bin/env bash
# Checks that every tracked C++ source (*.cpp, *.h) is formatted by the checked-in .clang-format:
# `clang-format --dry-run -Werror` on each; lists the files that differ and fails if any does.
# Run by scripts/test.sh (STMC_SKIP_FORMAT=1 skips it) and so by CI.
#   scripts/check_format.sh            # every tracked source
#   scripts/check_format.sh FILE...    # only these
# To fix a file: clang-format -i FILE (Debian: clang-format, version 14 in CI).
set -euo pipefail
cd "$(dirname "$0")/.."
fmt="${CLANG_FORMAT:-}"
if [ -z "$fmt" ]; then
  for c in clang-format-14 clang-format; do
    if command -v "$c" > /dev/null; then fmt="$c"; break; fi
  done
fi
if [ -z "$fmt" ]; then
  echo "check_format.sh: clang-format not found (Debian: apt-get install clang-format)" >&2
  exit 2
fi
if [ $# -gt 0 ]; then
  files=("$@")
else
  mapfile -t files < <(git ls-files -- '*.cpp' '*.h')
fi
# One clang-format process for all the files (a process per file takes 20 times longer).
bad=$("$fmt" --dry-run -Werror --style=file "${files[@]}" 2>&1 |
      sed -n 's/^\([^:]*\.\(cpp\|h\)\):[0-9]*:[0-9]*: error: .*/\1/p' | sort -u || true)
if [ -n "$bad" ]; then
  printf 'not formatted: %s\n' $bad
  echo "check_format.sh: $(printf '%s\n' $bad | wc -l) of ${#files[@]} files differ from" \
       ".clang-format (clang-format -i FILE)" >&2
  exit 1
fi
echo "check_format.sh: ${#files[@]} files formatted"

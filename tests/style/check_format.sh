#!/usr/bin/env bash
# The Style.ClangFormat test: every C++ file of the checkout (tracked, or new and not ignored)
# is formatted as .clang-format says, by the clang-format CI uses (Debian 12's, version 14).
# Names each file that is not, with the command that formats it. Exits 77 (skipped) outside a
# git checkout (e.g. a source archive), where which files are the project's is unknown.
# Usage: check_format.sh CLANG_FORMAT SOURCE_DIR
set -euo pipefail
clang_format="$1"
cd "$2"
if ! git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  echo "skipped: $2 is not a git checkout, so which files are tracked is unknown"
  exit 77
fi
mapfile -t files < <(git ls-files --cached --others --exclude-standard -- '*.h' '*.cc' '*.cpp' '*.hpp')
[ "${#files[@]}" -gt 0 ] || { echo "FAIL: no C++ file in the checkout at $PWD"; exit 1; }
# One clang-format for all of them (files deleted in the work tree but not yet in the index
# left out); each file that differs appears in its diagnostics as "FILE:LINE:COLUMN: error:".
present=()
for file in "${files[@]}"; do [ -f "$file" ] && present+=("$file"); done
report="$("$clang_format" --dry-run -Werror "${present[@]}" 2>&1)" || true
mapfile -t unformatted < <(sed -n 's/^\(.*\):[0-9]*:[0-9]*: error: code should be clang-formatted.*/\1/p' \
  <<<"$report" | sort -u)
if [ "${#unformatted[@]}" -ne 0 ]; then
  echo "FAIL: ${#unformatted[@]} of ${#files[@]} C++ files are not formatted as .clang-format says:"
  printf '  %s\n' "${unformatted[@]}"
  echo "format them with:"
  echo "  $clang_format -i ${unformatted[*]}"
  echo "(the first differences:)"
  grep -A2 -m5 ': error: code should be clang-formatted' <<<"$report" || true
  exit 1
fi
echo "ok: all ${#files[@]} C++ files are formatted ($("$clang_format" --version))"

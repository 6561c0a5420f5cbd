#!/usr/bin/env bash
# tools/check_format.sh [--fix]: every C++ file of src/, tests/ and tools/ is formatted as .clang-format says
# (clang-format-14); --fix rewrites them. CTest runs it as check_format.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CF="$(command -v clang-format-14 || command -v clang-format || true)"
[ -n "$CF" ] || { echo "check_format: clang-format-14 is not installed" >&2; exit 1; }
cd "$ROOT"
mapfile -t files < <(find src tests tools -name '*.cpp' -o -name '*.h' | sort)
if [ "${1:-}" = "--fix" ]; then
  "$CF" -i "${files[@]}"
  exit 0
fi
"$CF" --dry-run --Werror "${files[@]}"
echo "check_format: ${#files[@]} files formatted as .clang-format says"

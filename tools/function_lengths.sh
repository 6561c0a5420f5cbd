#!/usr/bin/env bash
# tools/function_lengths.sh [MAX] [DIR]: the longest functions in DIR (default src/), measured with
# universal-ctags (from its first line to its last); exits 1 if any is longer than MAX lines (default 150).
# CTest runs it as function_lengths.
set -euo pipefail
MAX="${1:-150}"
DIR="${2:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/src}"
command -v ctags >/dev/null || { echo "function_lengths: universal-ctags is not installed" >&2; exit 1; }
lengths="$(ctags -R --languages=C++ --kinds-C++=f --fields=+ne --output-format=u-ctags -f - "$DIR" |
  awk -F'\t' '{ l = e = 0; for (i = 1; i <= NF; i++) { if ($i ~ /^line:/) l = substr($i, 6); if ($i ~ /^end:/) e = substr($i, 5) }
               if (l && e) print e - l + 1, $2 ":" l, $1 }' | sort -rn)"
[ -n "$lengths" ] || { echo "function_lengths: no functions found in $DIR" >&2; exit 1; }
# sed and awk read all of their input: `head` would close the pipe early, and with pipefail the SIGPIPE of a
# list longer than the pipe's buffer would fail the check.
echo "$lengths" | sed -n 1,5p
longest="$(echo "$lengths" | awk 'NR == 1 { print $1 }')"
if [ "$longest" -gt "$MAX" ]; then
  echo "function_lengths: functions over $MAX lines:" >&2
  echo "$lengths" | awk -v max="$MAX" '$1 > max' >&2
  exit 1
fi
echo "function_lengths: the longest function has $longest lines (at most $MAX)"

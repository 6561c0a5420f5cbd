#!/usr/bin/env bash
# tools/check_comment_paths.sh [ROOT]: every file a comment in src/, tests/ or tools/ names must exist. A name is a
# token ending in .h .hpp .cpp .c .sh .py .js .mjs .md or .html (sh.h, bake/bake.h, tools/bench.md) inside a comment
# (// and /* */ in C++ and JavaScript, # in shell, Python, CMake and YAML, <!-- --> in HTML; not in strings);
# it exists when some file of the repository (git ls-files, tracked or untracked but not ignored) is that path or
# ends in /that path. Names of other projects' files are allowed by the list below. Prints every missing name
# with the file and line of its comment and exits 1; CTest runs it as check_comment_paths.
set -euo pipefail
ROOT="${1:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}"
cd "$ROOT"

# Files of other projects that comments may name (shell patterns, matched against the whole name as written).
ALLOWED=(
  'tiny_gltf.h' 'tinygltf.h'                                  # tinygltf
  'json.hpp' 'nlohmann/json.hpp'                              # nlohmann-json
  'CLI.hpp' 'CLI/CLI.hpp'                                     # CLI11
  'rtcore*.h' 'embree3/rtcore*.h'                             # Embree 3
  'three.js' 'three.module.js' 'GLTFLoader.js' 'OrbitControls.js' 'LightProbeGridWebGL.js'  # three.js and the addons tools/viewer loads
  'Node.js'                                                   # the JavaScript runtime, not a file
  'INDEX.md'                                                  # the sample models' index, in ../shared/gltf-samples
  'fs/ext4/ialloc.c'                                          # Linux (tools/bench.cpp)
)
echo "check_comment_paths: names allowed as other projects' files: ${ALLOWED[*]}"

if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  files="$(git ls-files --cached --others --exclude-standard)"
else
  files="$(find . -type f -not -path './.git/*' -not -path './build*' | sed 's|^\./||')"
fi
sources="$(echo "$files" | grep -E '^(src|tests|tools)/' |
  grep -E '(\.(h|hpp|cpp|cc|c|js|mjs|sh|py|yaml|yml|sbatch|html|cmake)|/CMakeLists\.txt|requirements\.txt)$' || true)"
[ -n "$sources" ] || { echo "check_comment_paths: no sources under $ROOT/src, tests, tools" >&2; exit 1; }

# Every name in a comment that is no file of the repository, as "FILE:LINE NAME" (and a last line "checked N").
list="$(mktemp)"
trap 'rm -f "$list"' EXIT
echo "$files" >"$list"
unknown="$(echo "$sources" | xargs -d '\n' awk -v list="$list" '
  BEGIN {
    # Every path of the repository and every suffix of one that starts after a slash.
    while ((getline path < list) > 0) {
      known[path] = 1
      while ((s = index(path, "/")) > 0) { path = substr(path, s + 1); known[path] = 1 }
    }
  }
  FNR == 1 {
    ext = FILENAME; sub(/.*\//, "", ext)
    if (ext ~ /\.(h|hpp|cpp|cc|c)$/) kind = "c"; else if (ext ~ /\.(js|mjs)$/) kind = "js"
    else if (ext ~ /\.html$/) kind = "html"; else if (ext ~ /(CMakeLists\.txt|\.cmake|\.txt)$/) kind = "cmake"; else kind = "hash"
    block = 0; raw = ""
  }
  function names(text,   t) {
    while (match(text, /[A-Za-z0-9_.\/-]*[A-Za-z0-9_]\.(hpp|cpp|html|mjs|cc|sh|py|js|md|h|c)([^A-Za-z0-9_]|$)/)) {
      t = substr(text, RSTART, RLENGTH)
      sub(/[^A-Za-z0-9_]$/, "", t)
      text = substr(text, RSTART + RLENGTH)
      checked++
      r = t
      while (r ~ /^\.\.?\//) sub(/^\.\.?\//, "", r)
      if (!(r in known)) print FILENAME ":" FNR " " t
    }
  }
  {
    line = $0; n = length(line); comment = ""; q = ""  # a string ends with its line at the latest
    for (i = 1; i <= n; i++) {
      ch = substr(line, i, 1)
      if (raw != "") {  # inside a C++ raw string R"d( ... )d"
        if (substr(line, i, length(raw)) == raw) { i += length(raw) - 1; raw = "" }
        continue
      }
      if (block) {
        if (kind == "html" ? substr(line, i, 3) == "-->" : substr(line, i, 2) == "*/") { block = 0; i += (kind == "html" ? 2 : 1); continue }
        comment = comment ch
        continue
      }
      if (q != "") {
        if (ch == "\\" && !(kind == "hash" && q == "'\''")) i++  # (no escapes in a shell '\''...'\'')
        else if (ch == q) q = ""
        continue
      }
      if (kind == "html") {
        if (substr(line, i, 4) == "<!--") { block = 1; i += 3 }
        continue
      }
      if (kind == "hash" || kind == "cmake") {  # (a CMake string is "..." only)
        if (ch == "#" && (i == 1 || substr(line, i - 1, 1) ~ /[ \t]/)) { comment = comment substr(line, i + 1); break }
        if (ch == "\"" || (ch == "'\''" && kind == "hash")) q = ch
        continue
      }
      if (substr(line, i, 2) == "//") { comment = comment substr(line, i + 2); break }
      if (substr(line, i, 2) == "/*") { block = 1; i++; continue }
      if (kind == "c" && ch == "R" && substr(line, i + 1, 1) == "\"" && substr(line, i - 1, 1) !~ /[A-Za-z0-9_]/) {
        d = substr(line, i + 2); p = index(d, "(")
        if (p > 0) { raw = ")" substr(d, 1, p - 1) "\""; i += 1 + p; continue }
      }
      if (ch == "\"" || (ch == "'\''" && !(kind == "c" && substr(line, i - 1, 1) ~ /[0-9]/)) || (kind == "js" && ch == "`")) q = ch
    }
    if (comment != "") names(comment)
  }
  END { print "checked " checked + 0 }')"

checked="$(echo "$unknown" | sed -n 's/^checked //p')"
missing=0
while read -r where name; do
  [ "$where" != checked ] || continue
  for pattern in "${ALLOWED[@]}"; do
    # shellcheck disable=SC2053
    [[ "$name" == $pattern ]] && continue 2
  done
  echo "check_comment_paths: $where: a comment names $name, which is no file of the repository" >&2
  missing=$((missing + 1))
done <<<"$unknown"

[ "$checked" -gt 0 ] || { echo "check_comment_paths: no file names found in comments (is the parser broken?)" >&2; exit 1; }
if [ "$missing" -gt 0 ]; then
  echo "check_comment_paths: $missing of the $checked names in comments name no file of the repository" >&2
  exit 1
fi
echo "check_comment_paths: $checked names in comments, each a file of the repository or of the list above"

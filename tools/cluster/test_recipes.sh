#!/usr/bin/env bash
# Proves the cluster recipes (README, "Sharding"): for each recipe file, takes its own bake and merge command
# lines (the lines that end in the marker comment "recipe: bake" or "recipe: merge"), runs the bake line once per
# shard, SHARDS=3 times, in a fresh output folder with the scheduler's index variable (the one the scheduler sets
# in each pod or task) exported as 0, 1 and 2, then runs the merge line, and checks that the merged bake equals
# one whole bake of the same input exactly (prtbake compare --max-abs 0 --rms 0).
#
#   tools/cluster/test_recipes.sh PRTBAKE INPUT     e.g. tools/cluster/test_recipes.sh build/prtbake assets/box_room.glb
#
# PRTBAKE is the prtbake binary, INPUT a .gltf/.glb (the Kubernetes merge also writes the baked glTF from it).
# Prints "recipe NAME: ok" per recipe; any failure exits non-zero.
set -euo pipefail

if [[ $# -ne 2 ]]; then
  echo "usage: $0 PRTBAKE INPUT" >&2
  exit 2
fi
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PRTBAKE="$1"
INPUT="$2"
SHARDS=3
export PRTBAKE INPUT SHARDS

WORK="$(mktemp -d "${TMPDIR:-/tmp}/prtbake-recipes.XXXXXX")"
# Removed when every recipe passed; kept (and named) after a failure, to look at the shards.
trap 'status=$?; if [[ $status -eq 0 ]]; then rm -rf -- "$WORK"; else echo "test_recipes: outputs kept in $WORK" >&2; fi' EXIT

# recipe_line FILE STEP: prints the one line of FILE that ends in the marker comment for STEP (bake or merge),
# without its leading whitespace (the YAML's lines are indented inside their block scalar); fails unless
# exactly one line carries the marker.
recipe_line() {
  local file="$1" step="$2"
  local -a found=()
  mapfile -t found < <(grep -E "#[[:space:]]*recipe:[[:space:]]*${step}[[:space:]]*\$" "$file" | sed -e 's/^[[:space:]]*//')
  if [[ ${#found[@]} -ne 1 ]]; then
    echo "test_recipes: $file: ${#found[@]} lines marked 'recipe: $step', expected exactly 1" >&2
    return 1
  fi
  printf '%s\n' "${found[0]}"
}

# run_recipe NAME FILE INDEX_VARIABLE
run_recipe() {
  local name="$1" file="$2" index_var="$3"
  local bake_line merge_line i
  bake_line="$(recipe_line "$file" bake)" || return 1
  merge_line="$(recipe_line "$file" merge)" || return 1
  if [[ "$bake_line" != *"$index_var"* ]]; then
    echo "test_recipes: $file: the bake line does not use \$$index_var: $bake_line" >&2
    return 1
  fi

  OUT="$(mktemp -d "$WORK/$name.XXXXXX")"
  export OUT
  for ((i = 0; i < SHARDS; i++)); do
    # A subshell, so that the index variable is set for this shard's bake only.
    if ! (export "$index_var=$i" && bash -c "$bake_line"); then
      echo "test_recipes: recipe $name: the bake line failed for $index_var=$i: $bake_line" >&2
      return 1
    fi
  done
  if ! bash -c "$merge_line"; then
    echo "test_recipes: recipe $name: the merge line failed: $merge_line" >&2
    return 1
  fi
  if [[ ! -f "$OUT/merged.json" ]]; then
    echo "test_recipes: recipe $name: the merge wrote no $OUT/merged.json" >&2
    return 1
  fi

  "$PRTBAKE" bake "$INPUT" -o "$OUT/whole.json" --quiet
  if ! "$PRTBAKE" compare "$OUT/merged.json" "$OUT/whole.json" --max-abs 0 --rms 0; then
    echo "test_recipes: recipe $name: the merged bake differs from one whole bake" >&2
    return 1
  fi
  echo "recipe $name: ok"
}

run_recipe kubernetes "$HERE/prtbake-job.yaml" JOB_COMPLETION_INDEX
run_recipe slurm "$HERE/bake_shards.sbatch" SLURM_ARRAY_TASK_ID

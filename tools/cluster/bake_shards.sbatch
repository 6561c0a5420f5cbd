#!/bin/bash
#SBATCH --job-name=prtbake
#SBATCH --cpus-per-task=32
#SBATCH --output=%x-%j.log
#
# A sharded prtbake bake on Slurm (README, "Sharding"): a job array whose task k bakes shard k of SHARDS, then
# the same script with the argument `merge`, as a job that runs once every task succeeded. INPUT and OUT must
# be on a file system shared by the nodes; sbatch passes the submitting shell's environment to the job.
#
#   export INPUT=library.glb OUT=shards SHARDS=16   # PRTBAKE too, if prtbake is not on the PATH
#   jobid=$(sbatch --parsable --array=0-$((SHARDS - 1)) tools/cluster/bake_shards.sbatch)
#   sbatch --dependency=afterok:$jobid --job-name=prtbake-merge tools/cluster/bake_shards.sbatch merge
#
# The array size must be SHARDS (here given from it); every task must run the same prtbake version with the
# same settings, which merge checks. The result is $OUT/merged.json and $OUT/merged.bin, byte-identical to one
# whole bake (but stats.seconds). The bake and merge command lines below are marked with a trailing comment
# that tools/cluster/test_recipes.sh extracts and runs locally, with SLURM_ARRAY_TASK_ID set to 0, 1, 2.
set -euo pipefail
: "${OUT:?set OUT to the output folder}"

if [[ "${1:-bake}" == merge ]]; then
  "${PRTBAKE:-prtbake}" merge "$OUT/merged.json" "$OUT"/shard-*.json  # recipe: merge
  "${PRTBAKE:-prtbake}" info "$OUT/merged.json"
else
  : "${INPUT:?set INPUT to the .gltf/.glb to bake}" "${SHARDS:?set SHARDS to the shard count}"
  : "${SLURM_ARRAY_TASK_ID:?submit as a job array: sbatch --array=0-\$((SHARDS - 1))}"
  mkdir -p "$OUT"
  "${PRTBAKE:-prtbake}" bake "$INPUT" -o "$OUT/shard-$SLURM_ARRAY_TASK_ID.json" --shard "$SLURM_ARRAY_TASK_ID/$SHARDS" --threads "${SLURM_CPUS_PER_TASK:-0}" --quiet  # recipe: bake
fi

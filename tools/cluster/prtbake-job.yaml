# A sharded prtbake bake on Kubernetes (README, "Sharding"): an Indexed Job whose pod k bakes shard k of
# SHARDS, then a Job that merges the shards (and writes the baked glTF). The input and the outputs live on a
# shared volume mounted at /data in every pod; the image must contain prtbake and a POSIX shell.
#
#   kubectl apply -f tools/cluster/prtbake-job.yaml -l prtbake-step=bake
#   kubectl wait --for=condition=complete job/prtbake-bake --timeout=24h
#   kubectl apply -f tools/cluster/prtbake-job.yaml -l prtbake-step=merge
#   kubectl wait --for=condition=complete job/prtbake-merge --timeout=1h && kubectl logs job/prtbake-merge
#
# The result: $OUT/merged.json, $OUT/merged.bin and $OUT/merged.glb, byte-identical to one whole bake (but
# stats.seconds). SHARDS must equal `completions`, and INPUT and OUT be the same in both Jobs; every pod
# must run the same prtbake version with the same settings, which merge checks. A failed pod is retried and
# its shard simply baked again. The bake and merge command lines below are marked with a trailing comment
# that tools/cluster/test_recipes.sh extracts and runs locally, with JOB_COMPLETION_INDEX set to 0, 1, 2.
apiVersion: batch/v1
kind: Job
metadata:
  name: prtbake-bake
  labels: {prtbake-step: bake}
spec:
  completionMode: Indexed  # each pod gets its index in JOB_COMPLETION_INDEX
  completions: 16          # the shard count: keep equal to SHARDS below
  parallelism: 16
  backoffLimit: 32         # failed pods are retried; a retried shard is simply baked again
  template:
    spec:
      restartPolicy: Never
      containers:
      - name: bake
        image: registry.example.com/prtbake:0.1.0
        env:
        - {name: INPUT, value: /data/library.glb}
        - {name: OUT, value: /data/prtbake-library}
        - {name: SHARDS, value: "16"}
        command: ["sh", "-c"]
        args:
        - |
          set -eu
          mkdir -p "$OUT"
          "${PRTBAKE:-prtbake}" bake "$INPUT" -o "$OUT/s$JOB_COMPLETION_INDEX.json" --shard "$JOB_COMPLETION_INDEX/$SHARDS" --quiet  # recipe: bake
        resources: {requests: {cpu: "16", memory: 32Gi}}
        volumeMounts: [{name: data, mountPath: /data}]
      volumes:
      - name: data
        persistentVolumeClaim: {claimName: prtbake-data}
---
apiVersion: batch/v1
kind: Job
metadata:
  name: prtbake-merge
  labels: {prtbake-step: merge}
spec:
  completions: 1
  backoffLimit: 1
  template:
    spec:
      restartPolicy: Never
      containers:
      - name: merge
        image: registry.example.com/prtbake:0.1.0
        env:
        - {name: INPUT, value: /data/library.glb}
        - {name: OUT, value: /data/prtbake-library}
        command: ["sh", "-c"]
        args:
        - |
          set -eu
          "${PRTBAKE:-prtbake}" merge "$OUT/merged.json" "$OUT"/s*.json --gltf "$OUT/merged.glb" --input "$INPUT"  # recipe: merge
          "${PRTBAKE:-prtbake}" info "$OUT/merged.json"
        resources: {requests: {cpu: "2", memory: 32Gi}}
        volumeMounts: [{name: data, mountPath: /data}]
      volumes:
      - name: data
        persistentVolumeClaim: {claimName: prtbake-data}

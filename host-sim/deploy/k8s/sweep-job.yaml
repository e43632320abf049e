# A sharded host-sim sweep on Kubernetes: an Indexed Job runs shard K/N in pod K-1
# (JOB_COMPLETION_INDEX), all writing to one shared volume; a merge Job waits until every
# shard's completion marker is there, then runs `host-sim sweep-merge` (which refuses, writing
# nothing, unless the set 1..N is complete). N is written in three places below: the Indexed
# Job's `completions`, and SWEEP_SHARDS in both Jobs; keep them equal.
#   kubectl apply -f host-sim/deploy/k8s/sweep-job.yaml
#   kubectl wait --for=condition=complete job/host-sim-sweep-merge --timeout=4h
# The image: see host-sim/deploy/README.md (a host-sim binary with libopenblas on the PATH).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: host-sim-sweep
spec:
  accessModes: ["ReadWriteMany"]   # every shard pod writes its own files into it
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: host-sim-sweep
spec:
  completionMode: Indexed
  completions: 8          # N shards
  parallelism: 8          # pods at once
  backoffLimitPerIndex: 2 # a failed shard is retried alone (Kubernetes >= 1.29)
  maxFailedIndexes: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: host-sim:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec host-sim sweep $SWEEP_ARGS
              --shard "$((JOB_COMPLETION_INDEX + 1))/$SWEEP_SHARDS"
              --out /data/sweep
          env:
            - name: SWEEP_SHARDS
              value: "8"
            - name: SWEEP_ARGS   # the sweep's points: identical for every shard
              value: "--speeds 0.25,0.5,1,2,4"
            - name: RAYON_NUM_THREADS
              value: "4"
          resources:
            requests: { cpu: "4", memory: 2Gi }
            limits: { memory: 4Gi }
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: host-sim-sweep }
---
apiVersion: batch/v1
kind: Job
metadata:
  name: host-sim-sweep-merge
spec:
  backoffLimit: 1
  activeDeadlineSeconds: 14400   # give up if the shards are not all done in 4 h
  template:
    spec:
      restartPolicy: Never
      initContainers:
        # Wait for every shard's completion marker (written after its CSV).
        - name: wait-for-shards
          image: busybox:1.36
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -e
              k=1
              while [ "$k" -le "$SWEEP_SHARDS" ]; do
                marker="/data/sweep/sweep-$k-of-$SWEEP_SHARDS.complete.json"
                until [ -f "$marker" ]; do sleep 10; done
                k=$((k + 1))
              done
          env:
            - name: SWEEP_SHARDS
              value: "8"
          volumeMounts:
            - { name: data, mountPath: /data }
      containers:
        - name: merge
          image: host-sim:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              files="";
              for k in $(seq 1 "$SWEEP_SHARDS"); do files="$files /data/sweep/sweep-$k-of-$SWEEP_SHARDS.csv"; done;
              exec host-sim sweep-merge --out /data/sweep $files
          env:
            - name: SWEEP_SHARDS
              value: "8"
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: host-sim-sweep }

# An `lsms montecarlo` study on Kubernetes: an Indexed Job runs one shard per completion index
# (JOB_COMPLETION_INDEX = I of N = completions) into a shared volume, then a merge Job.
#
#   kubectl apply -f deploy/k8s/montecarlo-job.yaml          # the shards
#   kubectl wait --for=condition=complete job/lsms-montecarlo --timeout=24h
#   then apply the second document (the merge Job) on its own, e.g. with yq or a copy of it
#
# The image is the one deploy/Containerfile builds (`docker build -f deploy/Containerfile -t
# lsms:0.1.0 .`, then push it where the cluster pulls from and prefix the name with that registry);
# the PVC `lsms-study` must be ReadWriteMany. A failed index is retried (backoffLimitPerIndex) and reproduces its part bit for bit.
apiVersion: batch/v1
kind: Job
metadata:
  name: lsms-montecarlo
spec:
  completionMode: Indexed
  completions: 100          # N shards
  parallelism: 20
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      # The image runs as user 10001 (deploy/Containerfile): the volume is made writable for it.
      securityContext: { fsGroup: 10001 }
      containers:
        - name: shard
          image: lsms:0.1.0
          resources:
            requests: { cpu: "1", memory: 512Mi }
          env:
            - name: RUNS
              value: "1000000"
            - name: SHARDS
              value: "100"    # = completions
          command: ["/bin/sh", "-c"]
          args:
            - exec lsms montecarlo --runs "$RUNS" --test all --seed 1 --out /study --jobs 1
              --shard "${JOB_COMPLETION_INDEX}/${SHARDS}"
          volumeMounts:
            - { name: study, mountPath: /study }
      volumes:
        - name: study
          persistentVolumeClaim: { claimName: lsms-study }
---
# Apply after the Job above completed: merges /study/part-*.parquet into runs.parquet and the summary.
apiVersion: batch/v1
kind: Job
metadata:
  name: lsms-montecarlo-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      securityContext: { fsGroup: 10001 }
      containers:
        - name: merge
          image: lsms:0.1.0
          command: ["lsms", "montecarlo", "merge", "/study"]
          volumeMounts:
            - { name: study, mountPath: /study }
      volumes:
        - name: study
          persistentVolumeClaim: { claimName: lsms-study }

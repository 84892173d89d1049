# 10^6 runs of scenarios/paper-mc.toml on Kubernetes: an Indexed Job of 1000 pods of 1000 runs
# (bench/cluster-campaign.sh reads the pod's JOB_COMPLETION_INDEX as shard index + 1), then a
# merge Job once every shard has completed. docs/benchmarks.md (§ Campaigns on a cluster).
#
# What you provide:
# - an image holding this repository at /rvdock with `rvdock` on PATH, for instance built
#   FROM a Rust image by copying the repository and running
#   `cargo install --locked --path crates/rvdock-cli`; set it in both `image:` fields;
# - a ReadWriteMany PersistentVolumeClaim named `rvdock-campaign` that all pods mount at
#   /campaign (each shard writes its own /campaign/paper-mc/shard-K/).
#
#   kubectl apply -f bench/cluster-campaign-k8s.yaml -l step=shards
#   kubectl wait --for=condition=complete --timeout=24h job/rvdock-campaign
#   kubectl apply -f bench/cluster-campaign-k8s.yaml -l step=merge
#
# A failed pod is retried with the same index, up to backoffLimitPerIndex times (Kubernetes
# 1.29 or later; drop the field on older clusters), and replaces its shard directory (--force).
# The merge refuses a campaign with a shard missing, so it only runs after the wait above.
apiVersion: batch/v1
kind: Job
metadata:
  name: rvdock-campaign
  labels:
    app: rvdock
    step: shards
spec:
  completionMode: Indexed
  completions: 1000
  parallelism: 100
  backoffLimitPerIndex: 3
  template:
    metadata:
      labels:
        app: rvdock
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: REGISTRY/rvdock:TAG
          workingDir: /rvdock
          command: ["bash", "bench/cluster-campaign.sh", "run"]
          env:
            - { name: RUNS, value: "1000000" }
            - { name: SEED, value: "1" }
            - { name: SHARDS, value: "1000" }
            - { name: OUT, value: /campaign/paper-mc }
            - { name: JOBS, value: "2" }
          resources:
            requests: { cpu: "2", memory: 256Mi }
            limits: { cpu: "2", memory: 512Mi }
          volumeMounts:
            - { name: campaign, mountPath: /campaign }
      volumes:
        - name: campaign
          persistentVolumeClaim: { claimName: rvdock-campaign }
---
# The merge of every shard into /campaign/paper-mc/merged/ (runs.csv, summaries).
apiVersion: batch/v1
kind: Job
metadata:
  name: rvdock-campaign-merge
  labels:
    app: rvdock
    step: merge
spec:
  backoffLimit: 2
  template:
    metadata:
      labels:
        app: rvdock
    spec:
      restartPolicy: OnFailure
      containers:
        - name: merge
          image: REGISTRY/rvdock:TAG
          workingDir: /rvdock
          command: ["bash", "bench/cluster-campaign.sh", "merge"]
          env:
            - { name: SHARDS, value: "1000" }
            - { name: OUT, value: /campaign/paper-mc }
          resources:
            requests: { cpu: "1", memory: 2Gi }
          volumeMounts:
            - { name: campaign, mountPath: /campaign }
      volumes:
        - name: campaign
          persistentVolumeClaim: { claimName: rvdock-campaign }

# A cdnc robustness study as a Kubernetes Indexed Job: pod I of N runs
#   cdnc study --shard I/N /study/study.json
# with I = JOB_COMPLETION_INDEX (set by Kubernetes for completionMode: Indexed), and writes its
# trial lines to /results/shard-I.jsonl on a shared volume. The lines of all shards sorted by
# trial are byte for byte those of the unsharded study. Merge step (README, "Kubernetes"):
#   kubectl apply -f deploy/kubernetes/study-job.yaml
#   kubectl wait --for=condition=complete job/cdnc-study --timeout=24h
#   (from a pod that mounts cdnc-study-results)
#   cat /results/shard-*.jsonl | LC_ALL=C sort -t: -k2,2n -s > trials.jsonl
#   cdnc study-summary < trials.jsonl > summary.json
# N appears twice and must agree: spec.completions and the SHARDS variable.
apiVersion: v1
kind: ConfigMap
metadata:
  name: cdnc-study
  labels:
    app.kubernetes.io/name: cdnc
    app.kubernetes.io/component: study
data:
  study.json: |
    {"base": {"controller": {"kind": "kanayama"}},
     "trials": 10000, "seed": 1,
     "variations": [{"field": "robot.mass", "uniform": [7, 13]},
                    {"field": "robot.inertia", "uniform": [0.238, 0.442]},
                    {"field": "initial_pose.x", "uniform": [-0.1, 0.5]},
                    {"field": "initial_pose.y", "uniform": [-0.3, 0.3]},
                    {"field": "initial_pose.theta", "uniform": [-0.5, 0.5]},
                    {"field": "disturbance.amplitude", "uniform": [0, 0.05]}],
     "failure": {"rms_position": 0.1}}
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: cdnc-study-results
  labels:
    app.kubernetes.io/name: cdnc
    app.kubernetes.io/component: study
spec:
  accessModes: ["ReadWriteMany"]  # every shard's pod writes its own file
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: cdnc-study
  labels:
    app.kubernetes.io/name: cdnc
    app.kubernetes.io/component: study
spec:
  completionMode: Indexed
  completions: 8       # N shards
  parallelism: 4       # P pods at a time
  backoffLimit: 8
  template:
    metadata:
      labels:
        app.kubernetes.io/name: cdnc
        app.kubernetes.io/component: study
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        fsGroup: 10001       # the image runs as 10001: the results volume must be writable
      containers:
        - name: study
          image: cdnc:latest   # the project's image (Dockerfile), pushed to your registry
          imagePullPolicy: IfNotPresent
          command: ["/bin/sh", "-c"]
          args:
            - >-
              /usr/local/bin/cdnc study --shard "$JOB_COMPLETION_INDEX/$SHARDS" --threads 1
              /study/study.json > "/results/shard-$JOB_COMPLETION_INDEX.jsonl.tmp"
              && mv "/results/shard-$JOB_COMPLETION_INDEX.jsonl.tmp" "/results/shard-$JOB_COMPLETION_INDEX.jsonl"
          env:
            - name: SHARDS
              value: "8"       # = spec.completions
          resources:
            requests:
              cpu: "1"
              memory: 256Mi
            limits:
              cpu: "1"
              memory: 512Mi
          volumeMounts:
            - name: study
              mountPath: /study
              readOnly: true
            - name: results
              mountPath: /results
      volumes:
        - name: study
          configMap:
            name: cdnc-study
        - name: results
          persistentVolumeClaim:
            claimName: cdnc-study-results

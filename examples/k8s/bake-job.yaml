# SPDX-License-Identifier: MIT
# Bake a scene as a Kubernetes Indexed Job: pod I (JOB_COMPLETION_INDEX) bakes shard I of
# SHARDS (= completions) into the shared volume; afterwards run examples/merge_shards.sh once
# (e.g. as a second Job on the same volume). The image holds vkskin and the scene with its models
# under /work (see examples/README.md).
apiVersion: batch/v1
kind: Job
metadata:
  name: vkskin-bake
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: bake
          image: registry.example.com/vkskin:latest
          workingDir: /work
          command: ["/bin/bash", "/work/examples/k8s/bake_task.sh"]
          env:
            - name: SHARDS
              value: "8"
            - name: SCENE
              value: data/scenes/plaza.json
            - name: OUT
              value: /shards
          resources:
            requests: {cpu: "1", memory: 4Gi}
          volumeMounts:
            - name: shards
              mountPath: /shards
      volumes:
        - name: shards
          persistentVolumeClaim:
            claimName: vkskin-shards

# rotordx dataset generation as a Kubernetes Indexed Job: the completion index is the shard.
#
#   kubectl apply -f deploy/k8s/generate-job.yaml
#   # when all completions succeed, merge on any pod with the volume mounted:
#   rotordx dataset merge --out /data/default /data/default/shard-*
#
# Set SHARDS to the same value as spec.completions. Pods are restartable: a rerun shard
# verifies its files and only produces what is missing.
apiVersion: batch/v1
kind: Job
metadata:
  name: rotordx-generate
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 8
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: generate
          image: rotordx:latest          # an image with the rotordx binary on PATH
          command: ["/bin/sh", "-c"]
          args:
            - >-
              rotordx generate /specs/default.toml
              --out /data/default/shard-${JOB_COMPLETION_INDEX}
              --shard ${JOB_COMPLETION_INDEX}/${SHARDS}
              --threads 2 --signals npy
          env:
            - name: SHARDS
              value: "16"
          resources:
            requests: { cpu: "2", memory: "2Gi" }
            limits: { cpu: "2", memory: "4Gi" }
          volumeMounts:
            - { name: data, mountPath: /data }
            - { name: specs, mountPath: /specs, readOnly: true }
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: rotordx-data }
        - name: specs
          configMap: { name: rotordx-specs }   # kubectl create configmap rotordx-specs --from-file=datasets/specs/

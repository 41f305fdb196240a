# A sweep as a Kubernetes Indexed Job: one shard per completion index, then merge.
#
#   kubectl apply -f scenarios/cluster/sweep-indexed-job.yaml
#   kubectl wait --for=condition=complete job/delta-twin-sweep --timeout=2h
#   # then, with the results volume mounted anywhere:
#   delta-twin sweep merge /results/robustness_disturbance
#
# Kubernetes sets JOB_COMPLETION_INDEX in every pod of an Indexed Job; `sweep --shard auto`
# reads it with JOB_COMPLETIONS, which must equal spec.completions (Kubernetes does not
# expose that number to the pod, so it is set here beside it). The image holds the
# delta-twin binary at /usr/local/bin and the repository's models/ and scenarios/ in /app.
apiVersion: batch/v1
kind: Job
metadata:
  name: delta-twin-sweep
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: delta-twin:latest
          workingDir: /app
          command:
            - delta-twin
            - sweep
            - scenarios/robustness_disturbance.toml
            - --samples
            - "200"
            - --seed
            - "1"
            - --jobs
            - "2"
            - --shard
            - auto
            - --out
            - /results/robustness_disturbance
            - --json
          env:
            - name: JOB_COMPLETIONS
              value: "8"
          resources:
            requests:
              cpu: "2"
              memory: 256Mi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: delta-twin-results

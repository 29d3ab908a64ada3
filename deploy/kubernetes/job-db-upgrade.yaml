# The schema upgrade, once per release, with the new image, before the Deployment rolls:
#   kubectl delete job regionmap-db-upgrade --ignore-not-found
#   kubectl apply -f job-db-upgrade.yaml && kubectl wait --for=condition=complete job/regionmap-db-upgrade
# It is safe to run again: a database at the newest revision is left as it is.
apiVersion: batch/v1
kind: Job
metadata:
  name: regionmap-db-upgrade
  labels:
    app.kubernetes.io/name: regionmap
    app.kubernetes.io/component: db-upgrade
spec:
  backoffLimit: 3
  activeDeadlineSeconds: 600
  ttlSecondsAfterFinished: 86400
  template:
    metadata:
      labels:
        app.kubernetes.io/name: regionmap-db-upgrade
    spec:
      restartPolicy: OnFailure
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: db-upgrade
          image: regionmap:0.1.0
          imagePullPolicy: IfNotPresent
          args: ["regionmap", "db", "upgrade"]
          env:
            - name: REGIONMAP_DATABASE_URL
              valueFrom:
                secretKeyRef:
                  name: regionmap
                  key: database-url
          resources:
            requests:
              cpu: 100m
              memory: 256Mi
            limits:
              memory: 512Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]

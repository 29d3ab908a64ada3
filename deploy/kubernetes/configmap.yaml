# Settings that are not secret (README, "Limits and settings"). The pod's memory limit in
# deployment.yaml is sized from REGIONMAP_WORKERS x REGIONMAP_WORKER_MEMORY_MB: change them together.
apiVersion: v1
kind: ConfigMap
metadata:
  name: regionmap
  labels:
    app.kubernetes.io/name: regionmap
data:
  REGIONMAP_HOST: "0.0.0.0"
  REGIONMAP_PORT: "8000"
  REGIONMAP_WORKERS: "2"
  REGIONMAP_WORKER_MEMORY_MB: "3072"
  REGIONMAP_REQUEST_TIMEOUT_S: "60"
  REGIONMAP_BODY_TIMEOUT_S: "120"
  REGIONMAP_MAX_BODY_BYTES: "67108864"
  REGIONMAP_LOG_FORMAT: "json"

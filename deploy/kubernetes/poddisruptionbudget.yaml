# A node drain never takes both replicas at once.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: regionmap
  labels:
    app.kubernetes.io/name: regionmap
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: regionmap

apiVersion: v1
kind: Service
metadata:
  name: regionmap
  labels:
    app.kubernetes.io/name: regionmap
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: regionmap
  ports:
    - name: http
      port: 80
      targetPort: http
      protocol: TCP

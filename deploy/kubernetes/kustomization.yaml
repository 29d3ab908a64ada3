# kubectl apply -k deploy/kubernetes   (set your registry's image with `kustomize edit set image`)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/part-of: regionmap
resources:
  - configmap.yaml
  - deployment.yaml
  - service.yaml
  - poddisruptionbudget.yaml
images:
  - name: regionmap
    newTag: 0.1.0

#!/usr/bin/env bash
# The deployment files against their schemas, offline (both validators bundle the schemas):
# deploy/kubernetes/*.yaml against the Kubernetes API schemas (kubernetes-validate, strict: unknown
# fields fail), for the newest and an older supported Kubernetes; deploy/compose.yaml against the
# compose-spec JSON schema (check-jsonschema's vendored copy; no docker compose on this machine).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
python -m pip install -q 'kubernetes-validate>=1.30' 'check-jsonschema>=0.28'
manifests=()
for f in deploy/kubernetes/*.yaml; do
  [ "$(basename "$f")" = kustomization.yaml ] || manifests+=("$f")  # kustomize's own file, not an API object
done
kubernetes-validate --strict --quiet "${manifests[@]}"
kubernetes-validate --strict --quiet -k 1.29.0 "${manifests[@]}"
echo "kubernetes-validate: ${#manifests[@]} manifests valid (1.37, 1.29)"
check-jsonschema --builtin-schema vendor.compose-spec deploy/compose.yaml

# updraft on Kubernetes: kubectl apply -k deploy/ (see deploy/kustomization.yaml).
apiVersion: v1
kind: Namespace
metadata:
  name: updraft

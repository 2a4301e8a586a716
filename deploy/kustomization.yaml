# Kubernetes: kubectl apply -k deploy/   (the manifests are in k8s/; written against the API
# and checked offline by tests/deploy/k8s_test.py; no live cluster has run them).
# The experiment and its aircraft's polar become ConfigMaps from the files below: point them
# at your own experiment (its polar_file relative to its folder: ../aircraft/ here).
namespace: updraft
resources:
  - k8s/namespace.yaml
  - k8s/discovery-server.yaml
  - k8s/farm.yaml
  - k8s/services.yaml
  - k8s/workers.yaml
configMapGenerator:
  - name: updraft-experiment
    files:
      - paper.textproto=experiments/paper.textproto
  - name: updraft-aircraft
    files:
      - AG35_T1_Re0.100_M0.00_N9.0.txt=aircraft/AG35_T1_Re0.100_M0.00_N9.0.txt

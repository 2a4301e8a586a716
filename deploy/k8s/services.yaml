# Atmosphere and glider, one of each per node (the farm routes a worker's orders through the
# glider on its node when there is one).
apiVersion: apps/v1
kind: DaemonSet
metadata:
  name: updraft-atmosphere
  namespace: updraft
  labels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: atmosphere}
spec:
  selector:
    matchLabels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: atmosphere}
  template:
    metadata:
      labels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: atmosphere}
    spec:
      containers:
        - name: atmosphere
          image: updraft:0.2
          command: ["updraft-atmosphere", "/etc/updraft/experiments/paper.textproto"]
          env:
            - {name: ROS_DISCOVERY_SERVER, value: "updraft-discovery.updraft.svc.cluster.local:11811"}
            - {name: UPDRAFT_DOMAIN_ID, value: "7"}
          volumeMounts:
            - {name: experiment, mountPath: /etc/updraft/experiments}
            - {name: aircraft, mountPath: /etc/updraft/aircraft}
      volumes:
        - name: experiment
          configMap: {name: updraft-experiment}
        - name: aircraft
          configMap: {name: updraft-aircraft}
---
apiVersion: apps/v1
kind: DaemonSet
metadata:
  name: updraft-glider
  namespace: updraft
  labels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: glider}
spec:
  selector:
    matchLabels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: glider}
  template:
    metadata:
      labels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: glider}
    spec:
      containers:
        - name: glider
          image: updraft:0.2
          command: ["updraft-glider", "/etc/updraft/experiments/paper.textproto"]
          env:
            - {name: ROS_DISCOVERY_SERVER, value: "updraft-discovery.updraft.svc.cluster.local:11811"}
            - {name: UPDRAFT_DOMAIN_ID, value: "7"}
          volumeMounts:
            - {name: experiment, mountPath: /etc/updraft/experiments}
            - {name: aircraft, mountPath: /etc/updraft/aircraft}
      volumes:
        - name: experiment
          configMap: {name: updraft-experiment}
        - name: aircraft
          configMap: {name: updraft-aircraft}

# The coordinator: one replica, its run log and output on a persistent volume, so that a
# rescheduled farm resumes the sweep (the run log is <out>.state).
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: updraft-farm
  namespace: updraft
  labels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: farm}
spec:
  serviceName: updraft-farm
  replicas: 1
  selector:
    matchLabels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: farm}
  template:
    metadata:
      labels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: farm}
    spec:
      containers:
        - name: farm
          image: updraft:0.2
          command: ["updraft-farm", "/etc/updraft/experiments/paper.textproto", "--out", "/data/paper", "--no-plots",
                    "--name", "farm"]
          env:
            - {name: ROS_DISCOVERY_SERVER, value: "updraft-discovery.updraft.svc.cluster.local:11811"}
            - {name: UPDRAFT_DOMAIN_ID, value: "7"}
          volumeMounts:
            - {name: data, mountPath: /data}
            - {name: experiment, mountPath: /etc/updraft/experiments}
            - {name: aircraft, mountPath: /etc/updraft/aircraft}
      volumes:
        - name: experiment
          configMap: {name: updraft-experiment}
        - name: aircraft
          configMap: {name: updraft-aircraft}
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests: {storage: 1Gi}

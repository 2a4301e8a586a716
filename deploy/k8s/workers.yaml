# Workers as a scalable set: kubectl -n updraft scale deployment updraft-worker --replicas=N.
# Each pod is a process instance; a restarted or rescheduled one is a new member and the farm
# re-issues what its predecessor held. The name is the pod's (downward API).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: updraft-worker
  namespace: updraft
  labels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: worker}
spec:
  replicas: 4
  selector:
    matchLabels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: worker}
  template:
    metadata:
      labels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: worker}
    spec:
      containers:
        - name: worker
          image: updraft:0.2
          command: ["/bin/sh", "-c", "exec updraft-worker /etc/updraft/experiments/paper.textproto --name \"$POD_NAME\""]
          env:
            - {name: ROS_DISCOVERY_SERVER, value: "updraft-discovery.updraft.svc.cluster.local:11811"}
            - {name: UPDRAFT_DOMAIN_ID, value: "7"}
            - name: POD_NAME
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
          resources:
            requests: {cpu: "1"}
          volumeMounts:
            - {name: experiment, mountPath: /etc/updraft/experiments}
            - {name: aircraft, mountPath: /etc/updraft/aircraft}
      volumes:
        - name: experiment
          configMap: {name: updraft-experiment}
        - name: aircraft
          configMap: {name: updraft-aircraft}

# A Fast DDS Discovery Server as a Service: clusters have no multicast. BACKUP (-b), its state
# on a volume, so that a restarted server re-matches what it knew (eProsima/Fast-DDS#2534).
# DDS-Security does not work with a Discovery Server before Fast DDS 2.10: a secure
# deployment uses unicast initial peers instead (README).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: updraft-discovery
  namespace: updraft
  labels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: discovery}
spec:
  replicas: 1
  selector:
    matchLabels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: discovery}
  template:
    metadata:
      labels: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: discovery}
    spec:
      containers:
        - name: server
          image: updraft:0.2
          workingDir: /var/lib/updraft-discovery
          command: ["fast-discovery-server", "-i", "0", "-l", "0.0.0.0", "-p", "11811", "-b",
                    "-x", "/opt/updraft/deploy/dds/discovery_server.xml"]
          ports:
            - {name: discovery, containerPort: 11811, protocol: UDP}
          volumeMounts:
            - {name: state, mountPath: /var/lib/updraft-discovery}
      volumes:
        - name: state
          emptyDir: {}
---
apiVersion: v1
kind: Service
metadata:
  name: updraft-discovery
  namespace: updraft
spec:
  selector: {app.kubernetes.io/name: updraft, app.kubernetes.io/component: discovery}
  ports:
    - {name: discovery, port: 11811, targetPort: 11811, protocol: UDP}

#!/usr/bin/python3
"""Offline check of deploy/k8s (no cluster here): every manifest parses and is complete, the
selectors match their pods, every volume, ConfigMap, Service and file a pod names exists,
the discovery address is the Service's, the farm keeps its run log on a persistent volume,
and every container runs one of updraft's executables. Exit 0 when all hold; each failure
is printed with the file and the object. Usage: k8s_test.py DEPLOY_DIR BIN_DIR"""
import os
import sys

import yaml

deploy, bin_dir = sys.argv[1], sys.argv[2]
failures = []


def fail(where, what):
    failures.append(f"{where}: {what}")


kustomization = yaml.safe_load(open(os.path.join(deploy, "kustomization.yaml")))
namespace = kustomization["namespace"]
generated = {}  # ConfigMap name -> keys
for gen in kustomization.get("configMapGenerator", []):
    keys = []
    for entry in gen["files"]:
        key, _, path = entry.partition("=")
        if not os.path.isfile(os.path.join(deploy, path or key)):
            fail("kustomization.yaml", f"configMapGenerator {gen['name']}: no file {path or key}")
        keys.append(key)
    generated[gen["name"]] = keys

listed = set(kustomization["resources"])
on_disk = {f"k8s/{f}" for f in os.listdir(os.path.join(deploy, "k8s")) if f.endswith(".yaml")}
for missing in on_disk - listed:
    fail("kustomization.yaml", f"{missing} is not in resources")

objects = []
for resource in kustomization["resources"]:
    for doc in yaml.safe_load_all(open(os.path.join(deploy, resource))):
        if doc is None:
            continue
        where = f"{resource} {doc.get('kind', '?')}/{doc.get('metadata', {}).get('name', '?')}"
        for field in ("apiVersion", "kind", "metadata"):
            if field not in doc:
                fail(where, f"no {field}")
        objects.append((where, doc))

services = {d["metadata"]["name"]: d for _, d in objects if d["kind"] == "Service"}
executables = {"updraft-farm", "updraft-atmosphere", "updraft-glider", "updraft-worker", "updraft-detector",
               "updraft", "fast-discovery-server"}
components = set()
for where, d in objects:
    if d["kind"] not in ("Deployment", "StatefulSet", "DaemonSet"):
        continue
    spec = d["spec"]
    template = spec["template"]
    labels = template["metadata"].get("labels", {})
    for k, v in spec["selector"]["matchLabels"].items():
        if labels.get(k) != v:
            fail(where, f"selector {k}={v} does not match the pod template's labels")
    components.add(labels.get("app.kubernetes.io/component"))
    pod = template["spec"]
    volumes = {v["name"]: v for v in pod.get("volumes", [])}
    for claim in spec.get("volumeClaimTemplates", []):
        volumes[claim["metadata"]["name"]] = {"persistentVolumeClaim": claim}
    for v in volumes.values():
        if "configMap" in v and v["configMap"]["name"] not in generated:
            fail(where, f"volume of ConfigMap {v['configMap']['name']}, which nothing makes")
    for c in pod["containers"]:
        mounts = {m["mountPath"]: m["name"] for m in c.get("volumeMounts", [])}
        for path, name in mounts.items():
            if name not in volumes:
                fail(where, f"mounts {name} at {path}: no such volume")
        argv = c["command"]
        line = " ".join(argv)
        exe = argv[0] if argv[0] != "/bin/sh" else argv[2].split()[1]
        if exe not in executables:
            fail(where, f"runs {exe}, not one of updraft's executables")
        elif exe.startswith("updraft") and not os.access(os.path.join(bin_dir, exe), os.X_OK):
            fail(where, f"{exe} is not built in {bin_dir}")
        # Files under a mounted ConfigMap must be keys of it.
        for word in line.replace('"', " ").split():
            for path, name in mounts.items():
                if word.startswith(path + "/") and "configMap" in volumes[name]:
                    key = word[len(path) + 1:]
                    if key not in generated.get(volumes[name]["configMap"]["name"], []):
                        fail(where, f"reads {word}, not in ConfigMap {volumes[name]['configMap']['name']}")
        env = {e["name"]: e for e in c.get("env", [])}
        if exe.startswith("updraft-"):
            server = env.get("ROS_DISCOVERY_SERVER", {}).get("value")
            if not server:
                fail(where, "no ROS_DISCOVERY_SERVER (clusters have no multicast)")
            else:
                host, _, port = server.rpartition(":")
                svc = host.split(".")[0]
                if host != f"{svc}.{namespace}.svc.cluster.local" or svc not in services:
                    fail(where, f"ROS_DISCOVERY_SERVER {server} is no Service of namespace {namespace}")
                elif not any(p["port"] == int(port) and p.get("protocol") == "UDP" for p in services[svc]["spec"]["ports"]):
                    fail(where, f"Service {svc} has no UDP port {port}")
            if env.get("UPDRAFT_DOMAIN_ID", {}).get("value") != "7":
                fail(where, "every process must share one DDS domain (UPDRAFT_DOMAIN_ID 7)")
        if exe == "updraft-farm":
            out = argv[argv.index("--out") + 1]
            data = [p for p, n in mounts.items() if out.startswith(p + "/") and "persistentVolumeClaim" in volumes[n]]
            if not data:
                fail(where, f"--out {out} is not on a persistent volume: a rescheduled farm could not resume")
for needed in ("farm", "atmosphere", "glider", "worker", "discovery"):
    if needed not in components:
        fail("deploy/k8s", f"no {needed}")
for _, d in objects:
    if d["kind"] == "DaemonSet" and d["metadata"]["name"] not in ("updraft-atmosphere", "updraft-glider"):
        fail("deploy/k8s", f"unexpected DaemonSet {d['metadata']['name']}")

for f in failures:
    print("FAIL", f)
print(f"{len(objects)} objects checked, {len(failures)} failures")
sys.exit(1 if failures else 0)

"""An hour (or --hours H) under faults: `scripts/soak --hours H --chaos SEED`.

Beside each other, on one machine, for H hours:
- a live fleet (N gliders at real time, the live atmosphere, the netto detector) and a
  reader of the detections that keeps up (`updraft echo detections --writer`, never faulted);
- paper sweeps one after another through one atmosphere, one glider and two workers, a new
  farm for each sweep, each sweep's results.pb compared byte for byte with the in-process one.
Every role but the reader is faulted, at seeded random times (mean --fault-every-s): SIGKILL
three times in ten (the soak restarts it 1-5 s later, as a supervisor would; a killed farm is
started again on the same folder and resumes), else SIGSTOP for 1-20 s (past the 10-s lease
or not) then SIGCONT.
Every 10 s it samples each process's resident memory and open descriptors.

It writes to --out (default out/soak): soak.json (every figure below), soak.csv (the samples),
faults.csv, soak.png (memory and descriptors over time, the faults marked) and soak.md.
What it reports:
- sweeps finished and whether every one was byte-identical to in process;
- detections lost between the detector and the reader: gaps in each detector writer's
  sequence numbers as the reader received them; apart from them, a new writer's first
  detections that never reached the reader (see report()); and, for the detector stopped at
  the end, what it says it published against what arrived;
- each process that lived 20 minutes or more: resident memory and descriptors from 10 minutes
  after its start to its end (target: growth at most 5 %). Memory swings with the work (a
  sweep's batches, then the heap given back between sweeps), so a single sample is a phase of
  that swing: each end is the highest of the 5 minutes there (from 10 to 15 minutes after its
  start; its last 5 minutes);
- any process that died unasked (not by a fault of the soak)."""
import csv, json, os, random, re, shutil, signal, subprocess, sys, tempfile, time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# UPDRAFT_BIN: binaries of their own (a copy of build/bin), so that a build meanwhile does not
# replace them under a running soak.
BIN = os.environ.get("UPDRAFT_BIN") or os.path.join(ROOT, "build", "bin")
RUNNING = []  # every process started, killed if the soak itself is stopped


def proc_figures(pid):
    """(resident kB, open descriptors) of a live process, or None."""
    try:
        kb = None
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    kb = int(line.split()[1])
        return kb, len(os.listdir(f"/proc/{pid}/fd"))
    except OSError:
        return None


class Role:
    """One long-lived process the soak runs, restarts and faults."""

    def __init__(self, name, argv, env, logs):
        self.name, self.argv, self.env, self.logs = name, argv, env, logs
        self.proc = None
        self.incarnation = 0
        self.started_at = None
        self.stopped_until = None  # SIGSTOPped until then
        self.restart_at = None  # killed by the soak: start again then
        self.died_unasked = []
        self.started_times = {}

    def start(self, now):
        self.incarnation += 1
        log = open(os.path.join(self.logs, f"{self.name}.{self.incarnation}.log"), "w")
        self.proc = subprocess.Popen(self.argv, env=self.env, stdout=log, stderr=subprocess.STDOUT)
        RUNNING.append(self.proc)
        log.close()
        self.started_at = now
        self.started_times[self.incarnation] = now
        self.restart_at = None

    def log_text(self, incarnation=None):
        try:
            return open(os.path.join(self.logs, f"{self.name}.{incarnation or self.incarnation}.log")).read()
        except OSError:
            return ""

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def kill(self, now, rng):
        self.cont(now)
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait()
        self.restart_at = now + rng.uniform(1, 5)

    def stop(self, now, seconds):
        self.proc.send_signal(signal.SIGSTOP)
        self.stopped_until = now + seconds

    def cont(self, now):
        if self.stopped_until is not None:
            self.proc.send_signal(signal.SIGCONT)
            self.stopped_until = None

    def terminate(self):
        if not self.alive():
            return None
        self.cont(0)
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(60)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait()


def memory_growth(key, s):
    """One process's (name, incarnation) samples [(t, rss_kb, fds)] -> its growth, or None when
    it lived less than 20 minutes: the highest RSS from 10 to 15 minutes after its start against
    the highest of its last 5 minutes, descriptors likewise."""
    start, end = s[0][0], s[-1][0]
    if end - start < 1200:
        return None
    early = [x for x in s if start + 600 <= x[0] <= start + 900]
    late = [x for x in s if x[0] >= end - 300]
    base_kb, last_kb = max(x[1] for x in early), max(x[1] for x in late)
    return {"process": key[0], "incarnation": key[1], "lived_s": round(end - start),
            "rss_mb_at_10_min": round(base_kb / 1024, 1), "rss_mb_at_end": round(last_kb / 1024, 1),
            "rss_growth_pct": round(100.0 * (last_kb - base_kb) / base_kb, 1),
            "fds_at_10_min": max(x[2] for x in early), "fds_at_end": max(x[2] for x in late)}


def chaos_soak(args):
    out = os.path.abspath(args.out)
    if os.path.exists(out):
        shutil.rmtree(out)
    os.makedirs(out)
    tmp = tempfile.mkdtemp(prefix="updraft-chaos-")
    logs = os.path.join(out, "logs")
    os.makedirs(logs)
    rng = random.Random(args.chaos)
    duration_s = args.hours * 3600.0
    live_domain, sweep_domain = args.domain, args.domain + 1
    live_env = dict(os.environ, UPDRAFT_DOMAIN_ID=str(live_domain))
    sweep_env = dict(os.environ, UPDRAFT_DOMAIN_ID=str(sweep_domain))
    try:
        # The live flight outlasts the soak; its route too.
        text = open(os.path.join(ROOT, "deploy/experiments/quick.textproto")).read()
        flight_s = int(duration_s) + 600
        text = re.sub(r"duration_s: \d+", f"duration_s: {flight_s}", text)
        text = re.sub(r"length_m: \d+", f"length_m: {10 * flight_s}", text)
        text = text.replace("../aircraft/", os.path.join(ROOT, "deploy/aircraft") + "/")
        live_exp = os.path.join(tmp, "soak-live.textproto")
        open(live_exp, "w").write(text)
        sweep_exp = args.experiment
        reference = os.path.join(tmp, "reference")
        print(f"chaos soak: {args.hours} h, seed {args.chaos}, a fault every {args.fault_every_s} s on average; "
              f"{args.gliders} live gliders, sweeps of {os.path.basename(sweep_exp)}; {os.cpu_count()} cores", flush=True)
        subprocess.run([os.path.join(BIN, "updraft"), "--log-level", "warn", "sweep", "--in-process", sweep_exp, "--out",
                        reference, "--no-plots"], check=True)
        reference_bytes = open(os.path.join(reference, "results.pb"), "rb").read()

        detections_path = os.path.join(out, "detections.jsonl")
        reader_out = open(detections_path, "w")
        reader = subprocess.Popen([os.path.join(BIN, "updraft"), "--log-level", "warn", "echo", "detections", "--writer"],
                                  env=live_env, stdout=reader_out, stderr=open(os.path.join(logs, "reader.log"), "w"))
        RUNNING.append(reader)
        b = lambda exe: os.path.join(BIN, exe)
        roles = {
            "live-atmosphere": Role("live-atmosphere", [b("updraft-atmosphere"), live_exp, "--live"], live_env, logs),
            "detector": Role("detector", [b("updraft-detector"), live_exp, "--method", "netto"], live_env, logs),
            "live-glider": Role("live-glider", [b("updraft-glider"), live_exp, "--live", "--fleet", str(args.gliders),
                                                "--name", "soak-fleet", "--alpha-deg", "1", "--real-time-factor", "1"],
                                live_env, logs),
            "atmosphere": Role("atmosphere", [b("updraft-atmosphere"), sweep_exp], sweep_env, logs),
            "glider": Role("glider", [b("updraft-glider"), sweep_exp], sweep_env, logs),
            "worker-1": Role("worker-1", [b("updraft-worker"), sweep_exp, "--name", "soak-w1"], sweep_env, logs),
            "worker-2": Role("worker-2", [b("updraft-worker"), sweep_exp, "--name", "soak-w2"], sweep_env, logs),
        }
        t0 = time.time()
        now = lambda: time.time() - t0
        for r in roles.values():
            r.start(now())
        # The farm: one sweep after another, each into its own folder; killed, it resumes there.
        sweep_k = 0
        sweep_out = lambda k: os.path.join(tmp, f"sweep-{k}")
        farm = Role("farm", [], sweep_env, logs)
        farm_argv = lambda k: [b("updraft-farm"), sweep_exp, "--out", sweep_out(k), "--no-plots", "--await-workers", "2"]
        farm.argv = farm_argv(0)
        farm.start(now())
        sweeps = []  # per finished sweep: {k, identical, restarts, wall_s}
        sweep_started, sweep_restarts = now(), 0
        faultable = list(roles.values()) + [farm]
        faults = []
        samples = []  # (t, role, incarnation, rss_kb, fds)
        next_fault = rng.expovariate(1.0 / args.fault_every_s)
        next_sample = 0.0
        while now() < duration_s:
            t = now()
            # The farm's sweep ended: check it, start the next.
            if farm.restart_at is None and not farm.alive():
                rc = farm.proc.returncode
                results = os.path.join(sweep_out(sweep_k), "results.pb")
                if rc == 0 and os.path.exists(results):
                    got = open(results, "rb").read()
                    sweeps.append({"sweep": sweep_k, "identical": got == reference_bytes, "farm_restarts": sweep_restarts,
                                   "wall_s": round(t - sweep_started, 1)})
                    shutil.rmtree(sweep_out(sweep_k), ignore_errors=True)
                    shutil.rmtree(sweep_out(sweep_k) + ".state", ignore_errors=True)
                    sweep_k += 1
                    sweep_started, sweep_restarts = t, 0
                else:
                    farm.died_unasked.append({"t_s": round(t, 1), "incarnation": farm.incarnation, "rc": rc,
                                              "log_tail": farm.log_text()[-2000:]})
                    sweep_restarts += 1
                farm.argv = farm_argv(sweep_k)
                farm.start(t)
            for r in roles.values():
                if r.restart_at is None and not r.alive():
                    r.died_unasked.append({"t_s": round(t, 1), "incarnation": r.incarnation, "rc": r.proc.returncode,
                                           "log_tail": r.log_text()[-2000:]})
                    r.start(t)
            for r in faultable:
                if r.restart_at is not None and t >= r.restart_at:
                    if r is farm:
                        sweep_restarts += 1
                    r.start(t)
                if r.stopped_until is not None and t >= r.stopped_until:
                    r.cont(t)
            candidates = [r for r in faultable if r.alive() and r.stopped_until is None]
            if t >= next_fault and candidates:
                victim = rng.choice(candidates)
                if rng.random() < 0.3:
                    victim.kill(t, rng)
                    faults.append((round(t, 1), victim.name, "SIGKILL", 0.0))
                else:
                    seconds = rng.uniform(1, 20)
                    victim.stop(t, seconds)
                    faults.append((round(t, 1), victim.name, "SIGSTOP", round(seconds, 1)))
                print(f"  {t:7.0f} s  {faults[-1][2]:7} {victim.name}"
                      + (f" for {faults[-1][3]:.1f} s" if faults[-1][2] == "SIGSTOP" else ""), flush=True)
                next_fault = t + rng.expovariate(1.0 / args.fault_every_s)
            if t >= next_sample:
                for r in faultable:
                    if r.alive():
                        f = proc_figures(r.proc.pid)
                        if f and f[0]:
                            samples.append((round(t, 1), r.name, r.incarnation, f[0], f[1]))
                f = proc_figures(reader.pid)
                if f and f[0]:
                    samples.append((round(t, 1), "reader", 1, f[0], f[1]))
                next_sample = t + 10.0
            time.sleep(0.2)
        # The end: faults over, every stopped process woken, the last sweep finished.
        for r in faultable:
            r.cont(now())
        for r in roles.values():
            if not r.alive():
                r.start(now())
        if farm.restart_at is not None:
            sweep_restarts += 1
            farm.start(now())
        try:
            farm_rc = farm.proc.wait(1800)
        except subprocess.TimeoutExpired:  # a stalled last sweep is a finding, reported below
            farm.proc.kill()
            farm_rc = farm.proc.wait()
        if farm_rc == 0:
            got = open(os.path.join(sweep_out(sweep_k), "results.pb"), "rb").read()
            sweeps.append({"sweep": sweep_k, "identical": got == reference_bytes, "farm_restarts": sweep_restarts,
                           "wall_s": round(now() - sweep_started, 1)})
        else:
            farm.died_unasked.append({"t_s": round(now(), 1), "incarnation": farm.incarnation, "rc": farm_rc,
                                      "log_tail": farm.log_text()[-2000:]})
        # The fleet first, then the detector (what it published reaches the reader), then the rest.
        end_rc = {}
        for name in ["live-glider", "detector", "live-atmosphere", "glider", "atmosphere", "worker-1", "worker-2"]:
            end_rc[name] = roles[name].terminate()
        time.sleep(2)  # the reader prints what it took (it reads every 100 ms)
        reader.send_signal(signal.SIGTERM)
        try:
            reader.wait(30)
        except subprocess.TimeoutExpired:
            reader.kill()
            reader.wait()
        reader_out.close()
        return report(args, out, roles, farm, sweeps, faults, samples, detections_path, end_rc, now())
    finally:
        for p in RUNNING:
            if p.poll() is None:
                p.send_signal(signal.SIGCONT)
                p.kill()
                p.wait()
        shutil.rmtree(tmp, ignore_errors=True)


def report(args, out, roles, farm, sweeps, faults, samples, detections_path, end_rc, elapsed_s):
    # Detections: per writer (one per detector incarnation), the sequence numbers received.
    writers = {}
    with open(detections_path) as f:
        for line in f:
            try:
                d = json.loads(line)
            except ValueError:
                continue
            w = writers.setdefault(d["writer"], {"first": d["sequence"], "last": d["sequence"], "count": 0, "gaps": 0,
                                                 "missing": 0})
            if w["count"] and d["sequence"] != w["last"] + 1:
                w["gaps"] += 1
                w["missing"] += max(0, d["sequence"] - w["last"] - 1)
            w["last"] = max(w["last"], d["sequence"])
            w["count"] += 1
    received = sum(w["count"] for w in writers.values())
    # Lost on the way: gaps in a writer's sequence once the reader had it. Apart from those,
    # a writer's first samples may never reach the reader: a detector that starts gets the
    # flight states' history (the glider writer's last 1000, TRANSIENT_LOCAL) at once, detects
    # in a burst before the reader has matched its writer, and its own writer keeps only its
    # last 1000: counted apart, as stale detections of a new writer.
    missing = sum(w["missing"] for w in writers.values())
    before_match = sum(w["first"] - 1 for w in writers.values())
    last_detector = roles["detector"].log_text()
    m = re.search(r"published (\d+) detections", last_detector)
    published_last = int(m.group(1)) if m else None
    last_writer = list(writers.values())[-1] if writers else None  # the last detector's (first heard of last)
    # Memory and descriptors: every process that lived 20 min or more, from 10 min after its start.
    series = {}
    for t, name, inc, kb, fds in samples:
        series.setdefault((name, inc), []).append((t, kb, fds))
    long_lived = [g for key, s in sorted(series.items()) if (g := memory_growth(key, s))]
    died = {r.name: r.died_unasked for r in list(roles.values()) + [farm] if r.died_unasked}
    summary = {
        "seed": args.chaos, "hours": args.hours, "elapsed_s": round(elapsed_s), "gliders": args.gliders,
        "faults": {"total": len(faults), "sigkill": sum(1 for f in faults if f[2] == "SIGKILL"),
                   "sigstop": sum(1 for f in faults if f[2] == "SIGSTOP"),
                   "by_role": {n: sum(1 for f in faults if f[1] == n) for n in sorted({f[1] for f in faults})}},
        "sweeps": {"finished": len(sweeps), "byte_identical": sum(1 for s in sweeps if s["identical"]),
                   "each": sweeps},
        "detections": {"received": received, "detector_writers": len(writers),
                       "lost_between_detector_and_reader": missing,
                       "first_of_a_new_writer_not_received": before_match,
                       "per_writer": [{"writer": k, **v} for k, v in writers.items()],
                       "sequence_gaps": sum(w["gaps"] for w in writers.values()),
                       "last_detector_published": published_last,
                       "last_writer_received": last_writer["count"] if last_writer else 0},
        "processes_20_min_or_more": long_lived,
        # Growth, not change: memory given back (the heap trimmed between sweeps) is no leak.
        "largest_rss_growth_pct": max((p["rss_growth_pct"] for p in long_lived), default=None),
        "died_unasked": died,
        "ended": end_rc,
    }
    json.dump(summary, open(os.path.join(out, "soak.json"), "w"), indent=1)
    with open(os.path.join(out, "soak.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "process", "incarnation", "rss_kb", "fds"])
        w.writerows(samples)
    with open(os.path.join(out, "faults.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "process", "fault", "stopped_s"])
        w.writerows(faults)
    plot(out, series, faults)
    lines = [f"# Chaos soak: {args.hours} h, seed {args.chaos}", "",
             f"- faults: {len(faults)} ({summary['faults']['sigkill']} SIGKILL, {summary['faults']['sigstop']} SIGSTOP): "
             + ", ".join(f"{n} {c}" for n, c in summary["faults"]["by_role"].items()),
             f"- sweeps finished: {len(sweeps)}, byte-identical to in process: {summary['sweeps']['byte_identical']}",
             f"- detections received: {received} from {len(writers)} detector writers; lost between the detector and "
             f"the reader (sequence gaps): {missing}; a new writer's first detections (its burst over the flight "
             f"states' history, before the reader matched it) not received: {before_match}",
             f"- processes that died unasked: {', '.join(f'{n} ({len(d)})' for n, d in died.items()) or 'none'}",
             "", "| process | incarnation | lived | RSS, highest of 10-15 min | of the last 5 min | growth | fds at 10-15 min | at the end |",
             "|---|---|---|---|---|---|---|---|"]
    for p in long_lived:
        lines.append(f"| {p['process']} | {p['incarnation']} | {p['lived_s']} s | {p['rss_mb_at_10_min']} MB | "
                     f"{p['rss_mb_at_end']} MB | {p['rss_growth_pct']:+.1f} % | {p['fds_at_10_min']} | {p['fds_at_end']} |")
    open(os.path.join(out, "soak.md"), "w").write("\n".join(lines) + "\n")
    print("\n".join(lines))
    ok = (missing == 0 and len(sweeps) > 0 and summary["sweeps"]["byte_identical"] == len(sweeps) and not died
          and (summary["largest_rss_growth_pct"] or 0) <= 5.0)
    print(f"targets {'met' if ok else 'NOT met'}; figures in {out}")
    return 0 if ok else 1


def plot(out, series, faults):
    """soak.png: each process's memory and descriptors over time, faults marked. Needs Debian's
    python3-matplotlib (scripts/setup installs it)."""
    script = r'''
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
out = sys.argv[1]
rows = list(csv.DictReader(open(out + "/soak.csv")))
faults = list(csv.DictReader(open(out + "/faults.csv")))
fig, (a, b) = plt.subplots(2, 1, figsize=(12, 8), sharex=True)
names = sorted({r["process"] for r in rows})
colours = {n: plt.cm.tab10(i % 10) for i, n in enumerate(names)}
for (n, inc) in sorted({(r["process"], r["incarnation"]) for r in rows}):
    s = [r for r in rows if r["process"] == n and r["incarnation"] == inc]
    t = [float(r["t_s"]) / 60 for r in s]
    label = n if inc == "1" else None
    a.plot(t, [int(r["rss_kb"]) / 1024 for r in s], color=colours[n], label=label, lw=1)
    b.plot(t, [int(r["fds"]) for r in s], color=colours[n], lw=1)
for f in faults:
    x = float(f["t_s"]) / 60
    for ax in (a, b):
        ax.axvline(x, color="red" if f["fault"] == "SIGKILL" else "orange", lw=0.4, alpha=0.5)
a.set_ylabel("resident memory (MB)")
b.set_ylabel("open descriptors")
b.set_xlabel("minutes (red: SIGKILL, orange: SIGSTOP)")
a.legend(fontsize=8, ncol=4)
a.set_title("updraft under seeded faults: each process incarnation")
fig.tight_layout()
fig.savefig(out + "/soak.png", dpi=110)
'''
    r = subprocess.run(["/usr/bin/python3", "-c", script, out], capture_output=True, text=True)
    if r.returncode != 0:
        print(f"soak.png not drawn: {r.stderr.strip()[-500:]}", file=sys.stderr)

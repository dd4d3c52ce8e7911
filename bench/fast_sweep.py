#!/usr/bin/env python3
"""A what-if sweep of fast simulations: the wall time of N simulations of
the capacity bench's crane (the 6.3.2 2-SMC on the 3-D boom, 1 ms step and
sample, record_every 20), each with its own payload (8-12 t), hoist
friction, switching gain and gusty wind (NPD gusts, 6-14 m/s mean, its own
direction and seed, on a 2 m^2 payload), run three ways in turn:

- `lanes`: one `cranetwin serve` (2 workers), the N posted to
  /api/v1/simulations with "pace": "fast"; its workers step runs of one
  plant four at a time over SIMD lanes;
- `alone`: the same service started with --no-lanes;
- `cli`: N `cranetwin simulate` processes, two at a time (one per core),
  what a CI script without the service would run.

Prints one line per way and round: the wall time from the first post (or
process) to the last run's end, the simulated seconds per wall second, and
for the service the share of its steps taken in lanes.

Usage (from the repository root, after `cargo build --release -p cranetwin`):
    python3 bench/fast_sweep.py --bin target/release/cranetwin --sims 8 --seconds 60 --rounds 3
"""

import argparse
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def sweep(n, seconds):
    with open(os.path.join(ROOT, "bench", "service-boom-3d-smc2.json")) as f:
        base = json.load(f)
    out = []
    for k in range(n):
        s = json.loads(json.dumps(base))
        s["name"] = f"sweep-{k}"
        s["duration_s"] = seconds
        s["reference"][0]["duration_s"] = seconds / 2
        f = k / max(n - 1, 1)
        s["model"]["params"] = {"payload_mass_kg": 8.0e3 + 4.0e3 * f}
        s["model"]["wind"] = {"payload_area_m2": 2.0}
        s["model"]["friction"] = {"viscous": [0.0, 0.0, 20.0 * f, 0.0, 0.0],
                                  "coulomb": [0.0, 0.0, 100.0 * f, 0.0, 0.0]}
        s["wind"] = {"mean_speed_m_s": 6.0 + 8.0 * f, "direction_rad": 0.4 * k,
                     "gust": {"kind": "npd"}, "components": 50, "seed": k}
        s["controller"]["law"]["eta"] = [25.0 + 10.0 * f, 30.0, 30.0]
        out.append(s)
    return out


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def request(base, method, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(base + path, data=data, method=method)
    if data is not None:
        req.add_header("content-type", "application/json")
    with urllib.request.urlopen(req, timeout=30) as r:
        return r.read().decode()


def metric(text, name):
    for line in text.splitlines():
        if line.startswith(name + " "):
            return float(line.split()[1])
    return float("nan")


def run_service(binary, scenarios, lanes, work):
    port, zport = free_port(), free_port()
    zconf = os.path.join(work, "z.json5")
    with open(zconf, "w") as f:
        f.write(
            '{ mode: "peer", listen: { endpoints: ["tcp/127.0.0.1:%d"] }, '
            "connect: { endpoints: [] }, scouting: { multicast: { enabled: false }, "
            "gossip: { enabled: false } } }" % zport
        )
    db = os.path.join(work, f"sweep-{time.time_ns()}.db")
    args = [binary, "serve", "--listen", f"127.0.0.1:{port}", "--db", db,
            "--zenoh-config", zconf, "--workers", "2"]
    if not lanes:
        args.append("--no-lanes")
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.time() + 30
        while True:
            try:
                request(base, "GET", "/readyz")
                break
            except OSError:
                if time.time() > deadline:
                    raise RuntimeError("the service did not come up")
                time.sleep(0.1)
        t0 = time.perf_counter()
        runs = [
            json.loads(request(base, "POST", "/api/v1/simulations",
                               {"scenario": s, "pace": "fast"}))["run_id"]
            for s in scenarios
        ]
        pending = set(runs)
        while pending:
            for r in list(pending):
                doc = json.loads(request(base, "GET", f"/api/v1/runs/{r}"))
                if doc["status"] != "running":
                    if doc["status"] != "finished":
                        raise RuntimeError(f"run {r}: {doc['status']}")
                    pending.discard(r)
            time.sleep(0.02)
        wall = time.perf_counter() - t0
        # The workers publish their counters once a second and when they
        # run out of runs.
        time.sleep(1.2)
        text = request(base, "GET", "/metrics")
        steps = metric(text, "cranetwin_steps_total")
        in_lanes = metric(text, "cranetwin_lane_steps_total")
        return wall, in_lanes / steps if steps else float("nan")
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def run_cli(binary, scenarios, work):
    files = []
    for s in scenarios:
        p = os.path.join(work, s["name"] + ".json")
        with open(p, "w") as f:
            json.dump(s, f)
        files.append(p)
    out = os.path.join(work, "cli-out")
    t0 = time.perf_counter()
    running = []
    queue = list(files)
    while queue or running:
        while queue and len(running) < 2:
            running.append(subprocess.Popen(
                [binary, "simulate", queue.pop(0), "--out", out],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        for p in list(running):
            if p.poll() is not None:
                if p.returncode != 0:
                    raise RuntimeError(f"simulate exited {p.returncode}")
                running.remove(p)
        time.sleep(0.005)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "cranetwin"))
    ap.add_argument("--sims", type=int, default=8)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    scenarios = sweep(a.sims, a.seconds)
    simulated = a.sims * a.seconds
    work = tempfile.mkdtemp(prefix="fast-sweep-")
    try:
        print(f"{a.sims} simulations of {a.seconds:g} s, {a.bin}")
        for r in range(a.rounds):
            for way in ("lanes", "alone", "cli"):
                if way == "cli":
                    wall, share = run_cli(a.bin, scenarios, work), None
                else:
                    wall, share = run_service(a.bin, scenarios, way == "lanes", work)
                lanes = "" if share is None else f", {100 * share:.1f} % of steps in lanes"
                print(f"round {r + 1} {way:>5}: {wall:7.2f} s wall, "
                      f"{simulated / wall:7.1f} simulated s per s{lanes}", flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())

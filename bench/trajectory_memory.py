#!/usr/bin/env python3
"""What concurrent full-trajectory fetches cost the service in memory.

Starts `BINARY serve` on a fresh database (Zenoh peer on a free loopback
port, no scouting), runs one simulation that stores nearly the largest
trajectory one answer may hold (2-D offshore gantry, every 1 ms step
stored: --seconds 1200 gives 1.2 M rows of 16 channels, 19.2 M values),
then fetches it in full as JSON by CONCURRENT clients at once, and reports
the service's resident memory before and its peak (VmHWM) after, with the
wall time and the answers' status codes. Standard library only.

    python3 bench/trajectory_memory.py target/release/cranetwin --concurrent 4

Pass two binaries to compare them in one run (each on its own database).
"""

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.request


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def status_kib(pid, field):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return 0


def request(url, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, headers={"content-type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=600) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def scenario(seconds):
    return {
        "name": "memory-bench", "model": {"kind": "gantry_2d"}, "initial": {"q": [0.0, 7.0, 0.0]},
        "duration_s": seconds, "step_s": 0.001, "record_every": 1,
        "sea": {"kind": "regular", "waves": {
            "heave": [{"amplitude": 0.02, "angular_frequency_rad_s": 1.25}],
            "roll": [{"amplitude": 0.05, "angular_frequency_rad_s": 1.0}]}},
        "reference": [{"kind": "hold", "value": 0.0}, {"kind": "hold", "value": 7.0},
                      {"kind": "hold", "value": 0.0}],
        "controller": {"period_s": 0.01, "law": {"kind": "pid", "gains": [
            {"kp": 40000.0, "ki": 1000.0, "kd": 30000.0},
            {"kp": 400000.0, "ki": 10000.0, "kd": 200000.0}]}},
    }


def measure(binary, seconds, concurrent):
    with tempfile.TemporaryDirectory(prefix="cranetwin-mem-") as d:
        zport = free_port()
        zenoh = os.path.join(d, "zenoh.json5")
        with open(zenoh, "w") as f:
            json.dump({"mode": "peer", "listen": {"endpoints": [f"tcp/127.0.0.1:{zport}"]},
                       "connect": {"endpoints": []},
                       "scouting": {"multicast": {"enabled": False},
                                    "gossip": {"enabled": False}}}, f)
        proc = subprocess.Popen(
            [binary, "serve", "--listen", "127.0.0.1:0", "--db", os.path.join(d, "m.db"),
             "--zenoh-config", zenoh],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            env={k: v for k, v in os.environ.items()
                 if k not in ("CRANETWIN_TOKEN", "CRANETWIN_CONFIG", "ZENOH_CONFIG")})
        try:
            base = None
            for line in proc.stderr:
                if line.startswith("cranetwin: listening on "):
                    base = line.split()[3]
                    break
            if base is None:
                sys.exit(f"{binary} did not start")
            threading.Thread(target=lambda: [None for _ in proc.stderr], daemon=True).start()
            code, body = request(f"{base}/api/v1/simulations",
                                 {"scenario": scenario(seconds), "pace": "fast"})
            if code != 202:
                sys.exit(f"simulation: {code} {body[:300]!r}")
            run = json.loads(body)["run_id"]
            while True:
                _, body = request(f"{base}/api/v1/runs/{run}")
                doc = json.loads(body)
                if doc["status"] != "running":
                    break
                time.sleep(0.2)
            if doc["status"] != "finished":
                sys.exit(f"the run ended {doc['status']}")
            time.sleep(1.0)
            rss_before = status_kib(proc.pid, "VmRSS")
            hwm_before = status_kib(proc.pid, "VmHWM")
            results = []

            def fetch():
                t0 = time.monotonic()
                code, body = request(f"{base}/api/v1/runs/{run}/trajectory")
                results.append((code, len(body), time.monotonic() - t0))

            t0 = time.monotonic()
            threads = [threading.Thread(target=fetch) for _ in range(concurrent)]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            wall = time.monotonic() - t0
            return {
                "binary": binary,
                "samples": doc["sample_count"],
                "channels": len(doc["columns"]),
                "concurrent": concurrent,
                "statuses": sorted(c for c, _, _ in results),
                "body_mb": round(max(n for _, n, _ in results) / 1e6, 1),
                "wall_s": round(wall, 2),
                "slowest_s": round(max(s for _, _, s in results), 2),
                "rss_before_mib": round(rss_before / 1024),
                "peak_before_mib": round(hwm_before / 1024),
                "peak_after_mib": round(status_kib(proc.pid, "VmHWM") / 1024),
            }
        finally:
            proc.terminate()
            proc.wait(timeout=30)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("binaries", nargs="+")
    ap.add_argument("--seconds", type=float, default=1200.0)
    ap.add_argument("--concurrent", type=int, default=4)
    a = ap.parse_args()
    for b in a.binaries:
        print(json.dumps(measure(b, a.seconds, a.concurrent)), flush=True)


if __name__ == "__main__":
    main()

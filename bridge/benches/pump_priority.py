#!/usr/bin/env python3
"""The outgoing pumps' priority, measured inside one run (docs/remote-controllers.md).

A realtime run of the default scenario through two bridges over loopback (two iceoryx2
domains stand for the two hosts). Every second, at the plant's progress line, both bridges'
outgoing pumps (`states-out`, `torques-out`) are set by `chrt` to SCHED_FIFO 60 (the
priority of Zenoh's threads, as before 2026-12-18) in even seconds and 61 (the bridge's
default since) in odd ones. The plant's trajectory.csv then gives the round trip
(`rtt_us`) of both settings, taken in turns, in the middle 0.8 s of each second: the host's
drift from one run to the next (often 20 %) does not enter the comparison.

Needs root (SCHED_FIFO) and a release build (`cargo build --release --workspace`).

    python3 bridge/benches/pump_priority.py [--seconds 20] [--bin target/release]
"""

import argparse
import csv
import glob
import os
import random
import re
import shutil
import subprocess
import tempfile

PUMPS = ("states-out", "torques-out")
PRIORITIES = (60, 61)


def pump_threads(pids):
    threads = []
    for pid in pids:
        for tid in os.listdir(f"/proc/{pid}/task"):
            try:
                with open(f"/proc/{pid}/task/{tid}/comm") as f:
                    if f.read().strip() in PUMPS:
                        threads.append(tid)
            except OSError:
                pass  # the thread ended meanwhile
    return threads


def set_priority(pids, priority):
    threads = pump_threads(pids)
    if len(threads) != 2:
        raise SystemExit(f"expected one pump in each bridge, found {threads}")
    for tid in threads:
        subprocess.run(["chrt", "-f", "-p", str(priority), tid], check=True)


def percentiles(values):
    values = sorted(values)
    n = len(values)
    return n, values[n // 2], values[int(n * 0.9)], values[int(n * 0.99)]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=int, default=20, help="length of the run (s)")
    parser.add_argument("--bin", default="target/release", help="folder of the binaries")
    args = parser.parse_args()
    if args.seconds < 4:
        parser.error("--seconds must be at least 4")
    binary = lambda name: os.path.join(args.bin, name)
    tag = f"pp{os.getpid()}"
    domain_plant, domain_controller = f"{tag}a_", f"{tag}b_"
    port = 20000 + random.randrange(20000)
    out = tempfile.mkdtemp(prefix="armhil-pump-priority-")
    bridges = [
        subprocess.Popen(
            [binary("armhil-bridge"), "--side", side, "--domain", domain, "--prefix", tag,
             endpoint_flag, f"tcp/127.0.0.1:{port}", "--progress-s", "0"],
            stderr=subprocess.DEVNULL,
        )
        for side, domain, endpoint_flag in [
            ("plant", domain_plant, "--listen"),
            ("controller", domain_controller, "--connect"),
        ]
    ]
    pids = [b.pid for b in bridges]
    controller = None
    try:
        controller = subprocess.Popen(
            [binary("armhil-controller"), "--domain", domain_controller, "--prefix", tag],
            stderr=subprocess.DEVNULL,
        )
        run = os.path.join(out, "run")
        plant = subprocess.Popen(
            [binary("armhil-plant"), "--domain", domain_plant, "--prefix", tag,
             "--duration", str(args.seconds), "--out", run],
            stderr=subprocess.PIPE, text=True,
        )
        priority_of_second = {}
        for line in plant.stderr:
            progress = re.search(r"t =\s+([\d.]+) s", line)
            if progress:
                second = round(float(progress.group(1)))
                priority = PRIORITIES[second % 2]
                set_priority(pids, priority)
                priority_of_second[second] = priority
        plant.wait()
        recordings = glob.glob(os.path.join(run, "**", "trajectory.csv"), recursive=True)
        if not recordings:
            raise SystemExit(f"armhil-plant exited with {plant.returncode} and wrote no trajectory.csv")
        controller.wait()
        with open(recordings[0]) as f:
            rows = list(csv.reader(line for line in f if not line.startswith("#")))
        header = rows[0]
        t_col, rtt_col = header.index("t"), header.index("rtt_us")
        samples = {p: [] for p in PRIORITIES}
        for row in rows[1:]:
            t, rtt = float(row[t_col]), float(row[rtt_col])
            second = int(t)
            if rtt == rtt and second in priority_of_second and 0.1 < t - second < 0.9:
                samples[priority_of_second[second]].append(rtt)
        print(f"round trip through two bridges, {args.seconds} s, the seconds taken in turns (µs)")
        for priority in PRIORITIES:
            n, p50, p90, p99 = percentiles(samples[priority])
            print(f"pumps at SCHED_FIFO {priority}: n {n}  p50 {p50:.1f}  p90 {p90:.1f}  p99 {p99:.1f}")
    finally:
        # A plant that failed leaves its controller waiting: it goes with the bridges.
        for process in ([controller] if controller else []) + bridges:
            if process.poll() is None:
                process.send_signal(2)
            process.wait()
        shutil.rmtree(out, ignore_errors=True)
        for leftover in glob.glob(f"/dev/shm/{tag}*"):
            os.remove(leftover)


if __name__ == "__main__":
    main()

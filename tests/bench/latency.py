#!/usr/bin/env python3
"""Command-to-plan latency of clearwayd over Zenoh, from Python, on the clutter-20 scene.

Starts a release daemon itself (`CLEARWAYD_RELEASE_BIN`, else
`$CARGO_TARGET_DIR/release/clearwayd`, else `target/release/clearwayd`; build it first with
`cargo build --release --bin clearwayd`), then measures:

1. 200 commands one after another: p50, p99, throughput;
2. 8 clients at once (each its own session), 200 commands each: p50, p99, throughput;
3. the daemon's RSS (VmRSS from /proc) sampled over 10 000 commands, and whether it stays flat.

Each run also prints the CPU time per plan of the daemon and of this client process (both
share the machine's cores), which is where the time under concurrency goes.

The clients' cyclic garbage collector is paused while a run is timed, as `timeit` does. A
plan parses into 500 to 1000 dicts and lists, so the collector runs about once per command
over the live objects of every client thread. A plan has no reference cycles (reference
counting frees it), so those passes free nothing, yet with 8 clients they took a fifth to a
quarter of the clients' CPU, which the daemon shares the cores with, and they pause the
thread being timed. `--client-gc` keeps the collector running.

Goals: p50 < 20 ms, p99 < 50 ms; the script tells for each run whether they are met. After
the concurrent run it also prints the bound the CPU sets: cores / CPU time per command (the
daemon's and the clients' together) is the most commands per second the machine can serve,
and the clients divided by that is the least mean latency with all of them waiting.

    python tests/bench/latency.py [--checks full|heuristic] [--rss-commands 10000]
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

from clearway import Commander, PerceptionPublisher, open_session

REPO = Path(__file__).resolve().parents[2]
COMMAND = "grasp the green bottle"


def release_binary() -> Path:
    if os.environ.get("CLEARWAYD_RELEASE_BIN"):
        return Path(os.environ["CLEARWAYD_RELEASE_BIN"])
    if os.environ.get("CARGO_TARGET_DIR"):
        return Path(os.environ["CARGO_TARGET_DIR"]) / "release" / "clearwayd"
    return REPO / "target" / "release" / "clearwayd"


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def cpu_seconds(pid: int) -> float:
    """User plus system CPU time of process `pid`, all its threads (from /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    k = min(len(ordered) - 1, max(0, round(q * (len(ordered) - 1))))
    return ordered[k]


def timed_commands(commander: Commander, n: int, checks: str) -> list[float]:
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        plan = commander.command(COMMAND, checks=checks)
        out.append(time.perf_counter() - t0)
        if plan.get("target") != "bottle_1":
            raise RuntimeError(f"unexpected plan: {json.dumps(plan)[:200]}")
    return out


@contextlib.contextmanager
def client_gc(keep_running: bool):
    """The clients' cyclic garbage collector paused for a timed run (unless `keep_running`),
    after a collection, and restored after it."""
    if keep_running:
        yield
        return
    was_enabled = gc.isenabled()
    gc.collect()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def report(name: str, latencies: list[float], wall: float, cpu: tuple[float, float]) -> tuple[float, float]:
    """One table row; `cpu` is (daemon, this client process) CPU seconds over the run."""
    p50, p99 = percentile(latencies, 0.50) * 1e3, percentile(latencies, 0.99) * 1e3
    n = len(latencies)
    daemon_ms, client_ms = cpu[0] / n * 1e3, cpu[1] / n * 1e3
    print(f"| {name:<24} | {n:>6} | {p50:>8.2f} | {p99:>8.2f} | {n / wall:>10.1f} | {daemon_ms:>11.2f} | {client_ms:>11.2f} |")
    return p50, p99


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checks", choices=["full", "heuristic"], default="full")
    parser.add_argument("--sequential", type=int, default=200)
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument("--per-client", type=int, default=200)
    parser.add_argument("--rss-commands", type=int, default=10_000)
    parser.add_argument("--binary", type=Path, help="the daemon to measure (default: the release build)")
    parser.add_argument("--client-gc", action="store_true",
                        help="keep the clients' cyclic garbage collector running while timing")
    args = parser.parse_args()

    binary = args.binary or release_binary()
    if not binary.exists():
        print(f"{binary} missing: cargo build --release --bin clearwayd", file=sys.stderr)
        return 2
    ep = f"tcp/127.0.0.1:{free_port()}"
    proc = subprocess.Popen([str(binary), "--robot", "justin", "--listen", ep],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    session = open_session(connect=[ep])
    ok = True
    try:
        commander = Commander(session, "justin", timeout=60)
        commander.wait_alive(timeout=60)
        perception = PerceptionPublisher(session, "justin")
        perception.publish_scene(REPO / "tests" / "fixtures" / "scenes" / "clutter-20.json")
        deadline = time.monotonic() + 20
        while len(commander.world()["objects"]) != 20:
            if time.monotonic() > deadline:
                raise RuntimeError("scene did not arrive")
            time.sleep(0.05)
        timed_commands(commander, 10, args.checks)  # warm-up

        gc_state = "running" if args.client_gc else "paused while timing"
        print(f"clearwayd {binary}, clutter-20, checks={args.checks}, clients' cyclic GC {gc_state}")
        print("| run                      |      n | p50 (ms) | p99 (ms) | plans / s  | daemon CPU  | client CPU  |")
        print("|                          |        |          |          |            | ms / plan   | ms / plan   |")
        print("|--------------------------|--------|----------|----------|------------|-------------|-------------|")
        with client_gc(args.client_gc):
            cpu0 = (cpu_seconds(proc.pid), time.process_time())
            t0 = time.perf_counter()
            seq = timed_commands(commander, args.sequential, args.checks)
            wall = time.perf_counter() - t0
        cpu = (cpu_seconds(proc.pid) - cpu0[0], time.process_time() - cpu0[1])
        p50, p99 = report("sequential", seq, wall, cpu)
        ok &= p50 < 20 and p99 < 50

        results: list[list[float]] = [[] for _ in range(args.clients)]
        sessions = [open_session(connect=[ep]) for _ in range(args.clients)]
        try:
            barrier = threading.Barrier(args.clients + 1)

            def client(i: int) -> None:
                c = Commander(sessions[i], "justin", timeout=120)
                barrier.wait()
                results[i] = timed_commands(c, args.per_client, args.checks)

            threads = [threading.Thread(target=client, args=(i,)) for i in range(args.clients)]
            for t in threads:
                t.start()
            with client_gc(args.client_gc):
                barrier.wait()
                cpu0 = (cpu_seconds(proc.pid), time.process_time())
                t0 = time.perf_counter()
                for t in threads:
                    t.join()
                wall = time.perf_counter() - t0
            cpu = (cpu_seconds(proc.pid) - cpu0[0], time.process_time() - cpu0[1])
        finally:
            for s in sessions:
                s.close()
        concurrent = [x for r in results for x in r]
        p50_all, p99_all = report(f"{args.clients} clients at once", concurrent, wall, cpu)
        # The daemon and the clients share the machine's cores: with every client's command
        # in flight, throughput cannot pass cores / CPU per command, and (Little's law) the
        # mean latency cannot fall below clients / throughput.
        cores = len(os.sched_getaffinity(0))
        cpu_ms = (cpu[0] + cpu[1]) / len(concurrent) * 1e3
        ceiling = cores / cpu_ms * 1e3
        print(f"\nCPU bound with {args.clients} clients: {cores} cores / {cpu_ms:.2f} ms of CPU per command "
              f"(daemon + clients) = {ceiling:.0f} commands/s at most, so a mean latency of at least "
              f"{args.clients / ceiling * 1e3:.1f} ms")

        samples: list[tuple[int, int]] = [(0, rss_kib(proc.pid))]
        step = max(1, args.rss_commands // 20)
        done = 0
        while done < args.rss_commands:
            n = min(step, args.rss_commands - done)
            timed_commands(commander, n, args.checks)
            done += n
            samples.append((done, rss_kib(proc.pid)))
        print("\nRSS (MiB) after n commands: " + ", ".join(f"{n}: {kib / 1024:.1f}" for n, kib in samples))
        half = len(samples) // 2
        first_half_max = max(k for _, k in samples[:half + 1])
        second_half_max = max(k for _, k in samples[half:])
        growth = (second_half_max - first_half_max) / 1024
        flat = growth <= max(2.0, 0.05 * first_half_max / 1024)
        print(f"RSS growth from the first to the second half: {growth:+.1f} MiB -> {'flat' if flat else 'GROWING'}")
        print(f"goals p50 < 20 ms and p99 < 50 ms, sequential: {'met' if ok else 'NOT met'}")
        concurrent_ok = p50_all < 20 and p99_all < 50
        print(f"goals p50 < 20 ms and p99 < 50 ms, {args.clients} clients at once: {'met' if concurrent_ok else 'NOT met'}")
        perception.close()
    finally:
        session.close()
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(timeout=30)
        print(f"clearwayd exited with {code}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

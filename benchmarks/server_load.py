"""Web server under load: `scout serve` (uvicorn, one process) on 127.0.0.1 with a
temporary workspace, one operation saved first, then N concurrent clients for D
seconds. Each client loops over four requests:

    POST /api/worlds/build   {"template": "EASY", "seed": <random>}
    POST /api/worlds/random  {"height": 16, "width": 16, "seed": <random>}
    GET  /api/operations/<the saved one>
    GET  /api/operations

Every latency is recorded; a non-2xx answer or an exception (timeout, refused
connection) counts as an error. The clients are threads with one httpx.Client each
(keep-alive), on the same machine as the server, so client and server share the
cores: the figures are for the pair, not for the server alone.

Prints a table (requests, errors, throughput and p50/p90/p99/max latency, overall and
per route) and, as its last line, one JSON object with the same figures.
Usage: python3 benchmarks/server_load.py [--clients 20] [--seconds 30] [--port P]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter, defaultdict
from pathlib import Path

import httpx

SAVED_OPERATION = "bench-operation"
ROUTES = ("POST /api/worlds/build", "POST /api/worlds/random", "GET /api/operations/{name}", "GET /api/operations")


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(port: int, folder: Path) -> tuple[subprocess.Popen, Path]:
    log = folder / "server.log"
    command = [
        sys.executable,
        "-m",
        "scoutsim.cli",
        "--workspace",
        str(folder / "ws.sqlite"),
        "serve",
        "--port",
        str(port),
        "--memories",
        str(folder / "memories"),
        "--log-level",
        "warning",
    ]
    with open(log, "wb") as out:
        process = subprocess.Popen(
            command,
            stdout=out,
            stderr=subprocess.STDOUT,
            env={**os.environ, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "1")},
        )
    return process, log


def wait_until_up(base: str, process: subprocess.Popen, log: Path, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise SystemExit(f"the server exited with {process.returncode}:\n{log.read_text(errors='replace')}")
        try:
            if httpx.get(f"{base}/api/health", timeout=2).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.1)
    raise SystemExit(f"the server did not answer within {timeout:.0f} s:\n{log.read_text(errors='replace')}")


def stop_server(process: subprocess.Popen) -> int:
    if process.poll() is None:
        process.send_signal(signal.SIGINT)  # uvicorn shuts down gracefully on SIGINT
        try:
            process.wait(timeout=15)
        except subprocess.TimeoutExpired:
            process.terminate()
            try:
                process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
    return process.returncode


class Recorder:
    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.latencies: dict[str, list[float]] = defaultdict(list)
        self.errors: dict[str, Counter] = defaultdict(Counter)

    def add(self, route: str, seconds: float, error: str | None) -> None:
        with self.lock:
            self.latencies[route].append(seconds)
            if error is not None:
                self.errors[route][error] += 1


def client_loop(index: int, base: str, stop_at: float, recorder: Recorder, size: int) -> None:
    rng = random.Random(index)  # each client's seeds are fixed; the interleaving is not
    requests = (
        (
            "POST /api/worlds/build",
            "POST",
            "/api/worlds/build",
            lambda: {"template": "EASY", "seed": rng.randrange(2**31)},
        ),
        (
            "POST /api/worlds/random",
            "POST",
            "/api/worlds/random",
            lambda: {"height": size, "width": size, "seed": rng.randrange(2**31)},
        ),
        ("GET /api/operations/{name}", "GET", f"/api/operations/{SAVED_OPERATION}", None),
        ("GET /api/operations", "GET", "/api/operations", None),
    )
    with httpx.Client(base_url=base, timeout=60) as client:
        while True:
            for route, method, path, body in requests:
                if time.monotonic() >= stop_at:
                    return
                start = time.perf_counter()
                error = None
                try:
                    response = client.request(method, path, json=body() if body else None)
                    response.read()
                    if not 200 <= response.status_code < 300:
                        error = f"HTTP {response.status_code}"
                except httpx.HTTPError as exc:
                    error = type(exc).__name__
                recorder.add(route, time.perf_counter() - start, error)


def percentile(ordered: list[float], q: float) -> float:
    """Nearest-rank percentile of an ascending list."""
    if not ordered:
        return float("nan")
    rank = max(1, min(len(ordered), int(-(-q * len(ordered) // 100))))
    return ordered[rank - 1]


def figures(latencies: list[float], errors: int, elapsed: float) -> dict:
    ordered = sorted(latencies)
    return {
        "requests": len(ordered),
        "errors": errors,
        "throughput_rps": len(ordered) / elapsed if elapsed else 0.0,
        **{f"p{q}_ms": percentile(ordered, q) * 1e3 for q in (50, 90, 99)},
        "max_ms": (ordered[-1] * 1e3) if ordered else float("nan"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--clients", type=int, default=20, help="concurrent clients (threads)")
    parser.add_argument("--seconds", type=float, default=30.0, help="how long the clients run")
    parser.add_argument("--port", type=int, default=None, help="TCP port (default: a free one)")
    parser.add_argument("--random-size", type=int, default=16, help="height and width of the random worlds")
    args = parser.parse_args()
    if args.clients < 1 or args.seconds <= 0:
        parser.error("--clients must be at least 1 and --seconds above 0")
    port = args.port or free_port()
    base = f"http://127.0.0.1:{port}"

    with tempfile.TemporaryDirectory(prefix="scout-server-load-") as folder:
        process, log = start_server(port, Path(folder))
        try:
            wait_until_up(base, process, log)
            saved = httpx.post(
                f"{base}/api/operations/run", json={"template": "EASY", "seed": 1, "save": SAVED_OPERATION}, timeout=60
            )
            if saved.status_code != 200:
                raise SystemExit(f"could not save the operation: {saved.status_code} {saved.text[:500]}")
            recorder = Recorder()
            start = time.monotonic()
            stop_at = start + args.seconds
            threads = [
                threading.Thread(
                    target=client_loop,
                    args=(i, base, stop_at, recorder, args.random_size),
                    name=f"client-{i}",
                    daemon=True,
                )
                for i in range(args.clients)
            ]
            for thread in threads:
                thread.start()
            for thread in threads:
                thread.join()
            elapsed = time.monotonic() - start
        finally:
            returncode = stop_server(process)

    per_route = {
        route: figures(recorder.latencies[route], sum(recorder.errors[route].values()), elapsed) for route in ROUTES
    }
    everything = [t for route in ROUTES for t in recorder.latencies[route]]
    overall = figures(everything, sum(sum(c.values()) for c in recorder.errors.values()), elapsed)
    error_kinds = Counter()
    for counts in recorder.errors.values():
        error_kinds.update(counts)

    print(
        f"scoutsim server load (python {platform.python_version()}, {os.cpu_count()} CPUs, uvicorn, one process): "
        f"{args.clients} clients for {args.seconds:g} s (measured {elapsed:.1f} s), random worlds "
        f"{args.random_size}x{args.random_size}"
    )
    header = (
        f"{'route':<30}{'requests':>9}{'errors':>8}{'req/s':>9}{'p50 ms':>9}{'p90 ms':>9}{'p99 ms':>9}{'max ms':>9}"
    )
    print(header)
    print("-" * len(header))
    for name, f in [*per_route.items(), ("overall", overall)]:
        if name == "overall":
            print("-" * len(header))
        print(
            f"{name:<30}{f['requests']:>9}{f['errors']:>8}{f['throughput_rps']:>9.1f}{f['p50_ms']:>9.1f}"
            f"{f['p90_ms']:>9.1f}{f['p99_ms']:>9.1f}{f['max_ms']:>9.1f}"
        )
    if error_kinds:
        print("errors: " + ", ".join(f"{kind} x{n}" for kind, n in error_kinds.most_common()))
    print(f"server exit code after SIGINT: {returncode}")
    print(
        json.dumps(
            {
                "benchmark": "server_load",
                "clients": args.clients,
                "seconds": args.seconds,
                "elapsed_s": elapsed,
                "random_size": args.random_size,
                "cpus": os.cpu_count(),
                "overall": overall,
                "routes": per_route,
                "error_kinds": dict(error_kinds),
                "server_exit_code": returncode,
            }
        )
    )


if __name__ == "__main__":
    main()

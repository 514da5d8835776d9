"""Two test hosts for a real Ray cluster, and the Ray nodes on them.

A host is a network namespace with a loopback and one end of a veth pair; the pair
joins the two namespaces on an address range of their own (10.213.0.0/24), with no
route anywhere else. IPv6 is switched off in both, so the only addresses a socket in
a namespace can be reached on are 127.0.0.1 and that namespace's veth address. Every
process of a host is started through `ip netns exec`, so nothing here can bind the
machine's own addresses.

A Ray node is `ray start ... --block` in its own process group
(`start_new_session=True`) with a temp dir of its own; it is ended by signalling that
group and the groups Ray gives its worker processes, each by its id — never
`ray stop`, which ends every Ray process on the machine. The cluster's
token, home and temp dirs live under one short folder in /tmp (unix socket paths are
limited to about 107 characters), so the user's `~/.ray` is never read or written.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

SUBNET = "10.213.0"
PORT = 6379


def run(*command: str, timeout: float = 30, check: bool = True, **kwargs) -> subprocess.CompletedProcess[str]:
    return subprocess.run(list(command), capture_output=True, text=True, timeout=timeout, check=check, **kwargs)


@dataclass
class Host:
    namespace: str
    interface: str
    address: str

    def command(self, *args: str) -> list[str]:
        return ["ip", "netns", "exec", self.namespace, *args]

    def run(self, *args: str, **kwargs) -> subprocess.CompletedProcess[str]:
        return run(*self.command(*args), **kwargs)

    def pids(self) -> list[int]:
        return [int(pid) for pid in run("ip", "netns", "pids", self.namespace).stdout.split()]

    def listeners(self) -> set[tuple[str, str]]:
        """(local address, owning processes) of every listening TCP socket."""
        found = set()
        for line in self.run("ss", "-ltnpH").stdout.splitlines():
            fields = line.split()
            found.add((fields[3], " ".join(fields[5:])))
        return found

    def addresses(self) -> dict[str, set[str]]:
        """Interface name -> its addresses (without prefix lengths)."""
        found: dict[str, set[str]] = {}
        for line in self.run("ip", "-o", "link", "show").stdout.splitlines():
            found[line.split(":")[1].strip().split("@")[0]] = set()
        for line in self.run("ip", "-o", "addr", "show").stdout.splitlines():
            fields = line.split()
            found[fields[1]].add(fields[3].split("/")[0])
        return found

    def reachable_on(self) -> set[str]:
        """The addresses a socket bound to the wildcard address can be reached on."""
        return {address for addresses in self.addresses().values() for address in addresses}


def make_hosts() -> tuple[Host, Host]:
    """Two namespaces joined by a veth pair; names unique to this process."""
    tag = f"{os.getpid() % 100000}{uuid.uuid4().hex[:3]}"
    hosts = (Host(f"scout-{tag}-a", f"sv{tag}a", f"{SUBNET}.1"), Host(f"scout-{tag}-b", f"sv{tag}b", f"{SUBNET}.2"))
    created = []
    try:
        for host in hosts:
            run("ip", "netns", "add", host.namespace)
            created.append(host)
        run("ip", "link", "add", hosts[0].interface, "type", "veth", "peer", "name", hosts[1].interface)
        for host in hosts:
            run("ip", "link", "set", host.interface, "netns", host.namespace)
            host.run("sysctl", "-qw", "net.ipv6.conf.all.disable_ipv6=1")
            host.run("sysctl", "-qw", "net.ipv6.conf.default.disable_ipv6=1")
            host.run("ip", "addr", "add", f"{host.address}/24", "dev", host.interface)
            host.run("ip", "link", "set", "lo", "up")
            host.run("ip", "link", "set", host.interface, "up")
    except BaseException:
        remove_hosts(created)
        raise
    return hosts


def remove_hosts(hosts: list[Host] | tuple[Host, ...]) -> list[str]:
    """Delete the namespaces (the veth pair goes with them); returns what was left
    running inside them, after ending it by pid (only this test starts processes there)."""
    left = []
    for host in hosts:
        for pid in host.pids():
            left.append(f"{host.namespace}: {_cmdline(pid)} (pid {pid})")
            _kill(pid)
    for host in hosts:
        run("ip", "netns", "delete", host.namespace, check=False)
    return left


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace").strip()
    except OSError:
        return "?"


def _kill(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.kill(pid, signal.SIGKILL)


def processes_mentioning(text: str) -> list[tuple[int, str]]:
    """(pid, command line) of the processes on the machine whose command line names
    `text` (a temp dir)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and int(entry.name) != os.getpid() and text in (line := _cmdline(int(entry.name))):
            found.append((int(entry.name), line[:160]))
    return found


@dataclass
class RayNode:
    host: Host
    process: subprocess.Popen[bytes]
    log: Path

    def alive(self) -> bool:
        return self.process.poll() is None

    def wait_started(self, timeout: float = 120) -> None:
        deadline = time.monotonic() + timeout
        while "Ray runtime started" not in self.log.read_text(errors="replace"):
            if not self.alive() or time.monotonic() > deadline:
                raise AssertionError(
                    f"ray start on {self.host.namespace} did not start:\n{self.log.read_text()[-3000:]}"
                )
            time.sleep(0.2)

    def groups(self) -> set[int]:
        """The node's process groups: its `ray start` group (gcs_server, raylet,
        agents) and, Ray 2.60 giving each worker process a group of its own, those
        of its workers — every group on its host but this test's own (a driver
        started from the test runs in the head's host, in the test's group)."""
        found = {self.process.pid}
        for pid in self.host.pids():
            with contextlib.suppress(ProcessLookupError):
                found.add(os.getpgid(pid))
        return found - {os.getpgrp()}

    def end(self) -> None:
        """The node dies: SIGKILL to each of its process groups, by its id, at once."""
        for group in self.groups():
            with contextlib.suppress(ProcessLookupError):
                os.killpg(group, signal.SIGKILL)
        self.process.wait(timeout=30)


# The head notices a dead node after `period × threshold` of failed health checks
# (Ray's default is about 15 s); a few seconds is enough between two namespaces.
FAST_HEALTH_CHECKS = {
    "RAY_health_check_initial_delay_ms": "1000",
    "RAY_health_check_period_ms": "1000",
    "RAY_health_check_timeout_ms": "1000",
    "RAY_health_check_failure_threshold": "3",
}


@dataclass
class RayCluster:
    head: Host
    worker: Host
    root: Path = field(default_factory=lambda: Path(tempfile.mkdtemp(prefix="rt-", dir="/tmp")))
    nodes: list[RayNode] = field(default_factory=list)

    def __post_init__(self) -> None:
        (self.root / "home").mkdir()
        token = self.root / "auth_token"
        token.write_text(uuid.uuid4().hex)
        token.chmod(0o600)
        self.env = {
            **os.environ,
            "HOME": str(self.root / "home"),
            "RAY_AUTH_MODE": "token",
            "RAY_AUTH_TOKEN_PATH": str(token),
            "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "1",  # with 0 a second node refuses to join
            "RAY_USAGE_STATS_ENABLED": "0",
            "OMP_NUM_THREADS": "1",
            **FAST_HEALTH_CHECKS,
        }

    @property
    def address(self) -> str:
        return f"{self.head.address}:{PORT}"

    def _start(self, host: Host, name: str, *args: str) -> RayNode:
        temp = self.root / f"{name}{len(self.nodes)}"
        log = self.root / f"{name}{len(self.nodes)}.log"
        command = host.command(
            sys.executable, "-m", "ray.scripts.scripts", "start", "--block", *args,
            "--node-ip-address", host.address, "--num-cpus", "1", "--object-store-memory", str(80 * 2**20),
            "--disable-usage-stats", "--include-log-monitor=false", "--temp-dir", str(temp),
        )  # fmt: skip
        with log.open("wb") as out:
            process = subprocess.Popen(
                command, stdout=out, stderr=subprocess.STDOUT, env=self.env, start_new_session=True
            )
        node = RayNode(host, process, log)
        self.nodes.append(node)
        return node

    def start(self) -> None:
        """The head, then the worker node as soon as the head's GCS listens."""
        head = self._start(self.head, "h", "--head", "--port", str(PORT), "--include-dashboard=false")
        deadline = time.monotonic() + 120
        while not any(address.endswith(f":{PORT}") for address, _ in self.head.listeners()):
            if not head.alive() or time.monotonic() > deadline:
                head.wait_started(timeout=0)  # raises, with the log
            time.sleep(0.2)
        worker = self.start_worker()
        head.wait_started()
        worker.wait_started()

    def start_worker(self) -> RayNode:
        return self._start(self.worker, "w", "--address", self.address)

    def scout(self, *args: str) -> subprocess.Popen[str]:
        """`scout ARGS` on the head's host, as a client of this cluster."""
        command = self.head.command(sys.executable, "-m", "scoutsim.cli", *args)
        return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=self.env)

    def processes(self) -> list[int]:
        """Processes on the machine whose command line names this cluster's folder."""
        return [pid for pid, _ in processes_mentioning(str(self.root))]

    def status(self) -> str:
        return self.head.run(
            sys.executable, "-m", "ray.scripts.scripts", "status", "--address", self.address, env=self.env, timeout=60
        ).stdout

    def active_nodes(self) -> int:
        """Nodes `ray status` lists as active (0 while the head is not answering)."""
        try:
            text = self.status()
        except (subprocess.CalledProcessError, subprocess.TimeoutExpired):
            return 0
        match = re.search(r"Active:\n(.*?)\nPending:", text, re.S)
        return len(re.findall(r"node_[0-9a-f]+", match.group(1))) if match else 0

    def wait_for(self, nodes: int, timeout: float = 90) -> None:
        deadline = time.monotonic() + timeout
        while self.active_nodes() != nodes:
            for node in self.nodes:
                if node.process.poll() not in (None, -signal.SIGKILL):
                    raise AssertionError(f"ray start exited: {node.log.read_text()[-3000:]}")
            if time.monotonic() > deadline:
                raise AssertionError(f"{nodes} active nodes not seen in {timeout} s:\n{self.status()}")
            time.sleep(1)

    def worker_alive(self) -> bool:
        return any(node.alive() for node in self.nodes if node.host is self.worker)

    def driver_logs(self) -> str:
        """The core logs of the drivers that joined the cluster (on the head's node)."""
        return "".join(
            path.read_text(errors="replace") for path in self.root.glob("h*/session_*/logs/python-core-driver-*.log")
        )

    def wait_empty(self, host: Host, timeout: float = 30) -> None:
        """Wait for a host's processes to end. Ray 2.60 puts each worker process in a
        process group of its own; a worker exits when it loses its raylet."""
        deadline = time.monotonic() + timeout
        while host.pids() and time.monotonic() < deadline:
            time.sleep(0.2)

    def close(self) -> list[str]:
        """End every node's process group (workers first), remove the temp folder;
        returns the processes that still named it afterwards (there should be none)."""
        for node in sorted(self.nodes, key=lambda node: node.host is self.head):
            node.end()
        for host in (self.worker, self.head):
            self.wait_empty(host)
        left = [f"{line} (pid {pid})" for pid, line in processes_mentioning(str(self.root))]
        shutil.rmtree(self.root, ignore_errors=True)
        return left

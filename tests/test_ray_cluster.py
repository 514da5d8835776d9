"""Studies on a real two-node Ray cluster: a head and a worker node on two test hosts
(network namespaces joined by a veth pair, tests/netns.py), driven through the CLI's
`--backend ray --address HEAD:PORT` from the head's host.

The first test runs an evaluation and a GA generation and finds the local backend's
rows; the second kills the worker node halfway through an evaluation and finds the run
finished on the head with the same rows, each unit stored once. Both check that every
listening socket is reachable only on loopback or the test hosts' own addresses, and
the fixture checks that no Ray process and no namespace is left behind.
"""

from __future__ import annotations

import json
import shutil
import sqlite3
import subprocess
import sys
import time
import warnings
from contextlib import closing
from pathlib import Path

import pytest

from scoutsim.experiments.training import TrainingSettings, train
from scoutsim.store.workspace import Workspace
from tests.netns import Host, RayCluster, make_hosts, remove_hosts, run

pytest.importorskip("ray")
pytestmark = [pytest.mark.ray, pytest.mark.slow]

WILDCARD = ("0.0.0.0", "*")


@pytest.fixture(scope="module")
def cluster():
    for tool in ("ip", "ss"):
        if shutil.which(tool) is None:
            pytest.fail(f"the cluster tests need `{tool}` (iproute2) to make and inspect the test hosts")
    try:
        hosts = make_hosts()
    except subprocess.CalledProcessError as error:
        pytest.fail(f"cannot make network namespaces (root or CAP_NET_ADMIN needed): {error.stderr.strip()}")
    ray = RayCluster(*hosts)
    left: list[str] = []
    try:
        ray.start()
        ray.wait_for(2)
        yield ray
    finally:
        left += ray.close()
        left += remove_hosts(hosts)
        namespaces = run("ip", "netns", "list").stdout
        assert not left, f"left running after the cluster was ended: {left}"
        assert all(host.namespace not in namespaces for host in hosts), namespaces


@pytest.fixture
def two_nodes(cluster):
    """The cluster with its worker node up (started again after the fault test)."""
    if not cluster.worker_alive():
        cluster.start_worker().wait_started()
    cluster.wait_for(2)
    return cluster


@pytest.fixture(scope="module")
def memory(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("memory") / "fh.scoutmem"
    train(TrainingSettings(goal="find-human", iterations=2, templates=("EASY",), test_operations=2, seed=1), path)
    return path


def scout_here(*args: str) -> subprocess.CompletedProcess[str]:
    """The local backend's run, in this machine's own namespace (it opens no socket)."""
    return run(sys.executable, "-m", "scoutsim.cli", *args, timeout=300)


RAY_BUG = "You have likely discovered a bug in Ray"
"""What Ray's driver prints when one of its internal checks fails. Seen once in
about thirty runs here ("Tried to complete task that was not pending": a race in
Ray's task manager of the kind ray-project/ray#54798 describes); the run stops as if
it crashed, and the same command carries on from the results store."""


def title(pid: int) -> str:
    """A process's title (a Ray worker's names the task it runs: ray::run_unit)."""
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")[0].decode(errors="replace")
    except OSError:
        return ""


class Watch:
    """A CLI run on the cluster, sampling both hosts' listening sockets and the
    process titles of their Ray workers until it ends."""

    def __init__(self, cluster: RayCluster, *args: str) -> None:
        self.cluster = cluster
        self.args = (*args, "--address", cluster.address)
        self.process = cluster.scout(*self.args)
        self.listeners: dict[str, set[tuple[str, str]]] = {
            cluster.head.namespace: set(),
            cluster.worker.namespace: set(),
        }
        self.titles: dict[str, set[str]] = {name: set() for name in self.listeners}

    def sample(self) -> None:
        for host in (self.cluster.head, self.cluster.worker):
            self.listeners[host.namespace] |= host.listeners()
            self.titles[host.namespace] |= {title(pid) for pid in host.pids()}

    def running_on(self, host: Host) -> bool:
        """A work unit is running on the host's node now."""
        return any(title(pid) == "ray::run_unit" for pid in host.pids())

    def finish(self, timeout: float = 240) -> str:
        deadline = time.monotonic() + timeout
        while True:
            while self.process.poll() is None and time.monotonic() < deadline:
                self.sample()
                time.sleep(0.25)
            if self.process.poll() is None:
                self.process.kill()
            out, err = self.process.communicate()
            if self.process.returncode == 0 or RAY_BUG not in err:
                break
            warnings.warn(f"Ray's driver failed an internal check; the run carries on: {err[-600:]}", stacklevel=2)
            self.process = self.cluster.scout(*self.args)
        assert self.process.returncode == 0, err[-4000:]
        return out


def assert_only_own_addresses(watch: Watch) -> None:
    """Every listening socket of the run was on loopback or its host's veth address.

    Ray 2.60's gRPC servers (GCS, raylet, core workers) bind the wildcard address
    unless a node's address is 127.0.0.1; there is no flag to bind them to the node
    address. Inside a test host a wildcard socket is reachable only on that
    namespace's own interfaces, so the check asserts that those are loopback and the
    veth pair's end with exactly the two allowed addresses (IPv6 is off there)."""
    for host in (watch.cluster.head, watch.cluster.worker):
        own = {"127.0.0.1", host.address}
        assert host.reachable_on() == own, host.addresses()
        sockets = watch.listeners[host.namespace]
        assert any("raylet" in users for _, users in sockets), f"no Ray listener seen on {host.namespace}"
        for address, users in sockets:
            bound = address.rsplit(":", 1)[0]
            assert bound in own or bound in WILDCARD, f"{users} listens on {address} in {host.namespace}"
    named = watch.cluster.processes()
    inside = set(watch.cluster.head.pids() + watch.cluster.worker.pids())
    for pid in named:  # every process of the cluster lives on a test host
        assert pid in inside or not Path(f"/proc/{pid}").exists(), f"pid {pid} runs outside the test hosts"


def test_an_evaluation_and_a_ga_generation_on_two_nodes_give_the_local_rows(two_nodes, memory, tmp_path):
    cluster = two_nodes
    evaluate = ["evaluate", "--controllers", f"random,heuristic,scout:{memory}", "--templates", "EASY,HARD"]
    evaluate += ["--worlds", "6", "--per-world", "5", "--seed", "11", "--name", "cluster-eval", "--json"]
    tune = ["tune", "--memory", str(memory), "--population", "2", "--generations", "1", "--mutants", "1"]
    tune += ["--crossovers", "1", "--elite", "1", "--operations", "EASY=6,MEDIUM=4,HARD=4", "--seed", "5"]
    tune += ["--name", "cluster-ga"]
    ray, local = tmp_path / "ray.sqlite", tmp_path / "local.sqlite"

    watch = Watch(cluster, "--workspace", str(ray), *evaluate, "--backend", "ray")
    printed = watch.finish()
    assert cluster.active_nodes() == 2, cluster.status()
    tuned = Watch(cluster, "--workspace", str(ray), *tune, "-o", str(tmp_path / "ray.json"), "--backend", "ray")
    tuned.finish()
    assert cluster.active_nodes() == 2, cluster.status()

    expected = scout_here("--workspace", str(local), *evaluate, "--workers", "2").stdout
    scout_here("--workspace", str(local), *tune, "-o", str(tmp_path / "local.json"), "--workers", "2")

    assert json.loads(printed) == json.loads(expected)
    stored, reference = Workspace(ray), Workspace(local)
    rows = stored.experiment_rows("cluster-eval")
    assert len(rows) == 60 * 3 and rows == reference.experiment_rows("cluster-eval")
    assert stored.data("cluster-ga") == reference.data("cluster-ga")
    assert (tmp_path / "ray.json").read_text() == (tmp_path / "local.json").read_text()

    for host in (cluster.head, cluster.worker):  # the evaluation's units (seconds each) ran on both nodes
        assert "ray::run_unit" in watch.titles[host.namespace], f"no unit seen on {host.namespace}"
    assert_only_own_addresses(watch)
    assert_only_own_addresses(tuned)


def stored_units(path: Path, name: str) -> int:
    try:
        return len(Workspace(path).stored_units(name))
    except Exception:  # not created yet, or busy
        return 0


def test_killing_the_worker_node_mid_study_finishes_on_the_head_with_every_row_once(two_nodes, tmp_path):
    cluster = two_nodes
    evaluate = ["evaluate", "--templates", "EASY,MEDIUM,HARD", "--worlds", "20", "--per-world", "5", "--seed", "23"]
    evaluate += ["--name", "cluster-fault"]
    ray, local = tmp_path / "ray.sqlite", tmp_path / "local.sqlite"
    units = 300 // 25

    for attempt in range(3):  # on a loaded machine the head may finish the study before the worker runs a unit
        if attempt:  # a fresh workspace, so the run starts from nothing again
            for leftover in (ray, Path(f"{ray}-wal"), Path(f"{ray}-shm"), tmp_path / "ray.csv"):
                leftover.unlink(missing_ok=True)
        watch = Watch(
            cluster, "--workspace", str(ray), *evaluate, "--out", str(tmp_path / "ray.csv"), "--backend", "ray"
        )
        deadline = time.monotonic() + 120
        while not (watch.running_on(cluster.worker) and stored_units(ray, "cluster-fault") >= 1):
            if watch.process.poll() is not None:
                break
            assert time.monotonic() < deadline, "no unit seen on the worker node in 120 s"
            watch.sample()
            time.sleep(0.1)
        if watch.process.poll() is None:
            break
    else:
        raise AssertionError("in 3 runs the study finished before a unit ran on the worker node")
    stored_at_kill = stored_units(ray, "cluster-fault")
    worker = next(node for node in cluster.nodes if node.host is cluster.worker and node.alive())
    worker.end()  # the node dies with a unit in flight: each of its process groups, at once
    watch.finish()

    assert 1 <= stored_at_kill < units
    # the head marks the node dead after a few failed health checks (seconds), which can come
    # after the study's last unit when the head alone finished it quickly
    cluster.wait_for(1, timeout=60)
    driver = cluster.driver_logs()  # Ray's own account: the unit in flight died with its node and ran again
    assert "failed with error NODE_DIED" in driver and "Attempting to resubmit task" in driver
    cluster.wait_empty(cluster.worker)  # nothing of the node is left on its host
    assert not cluster.worker.pids(), [title(pid) for pid in cluster.worker.pids()]

    scout_here("--workspace", str(local), *evaluate, "--out", str(tmp_path / "local.csv"), "--workers", "2")
    assert (tmp_path / "ray.csv").read_text() == (tmp_path / "local.csv").read_text()
    stored = Workspace(ray).stored_units("cluster-fault")
    assert sorted(stored) == list(range(units))  # each unit once (the table's key), none lost
    rows = [row for unit in sorted(stored) for row in stored[unit]]
    keys = {(row["controller"], row["template"], row["world_index"], row["operation_index"]) for row in rows}
    assert len(rows) == len(keys) == 300 * 2
    assert rows == Workspace(local).experiment_rows("cluster-fault")
    with closing(sqlite3.connect(ray)) as db:
        count = db.execute(
            "SELECT COUNT(*), COUNT(DISTINCT unit) FROM experiment_units WHERE experiment = 'cluster-fault'"
        )
        assert count.fetchone() == (units, units)
    assert_only_own_addresses(watch)

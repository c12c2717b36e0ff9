"""Sweeps on Dask: the same D as in-process, nothing lost or doubled when processes are killed.

The cluster is real and local: a ``dask scheduler`` and two ``dask worker`` processes on
127.0.0.1, started by the fixtures below (``python -m distributed.cli.dask_scheduler`` and
``...dask_worker``, what the ``dask scheduler`` / ``dask worker`` commands run), each in its
own process group so that a test can SIGKILL a whole worker (nanny and worker process) or a
client, and the finalizer can always tear everything down.

"Exactly once" means, for the store a sweep leaves behind: one record file per grid point,
named by the point's key (so two writers of one point cannot make two files); no temporary
file left, except one a SIGKILLed process may have been writing; and each point's ``D``,
``status`` and ``mode`` equal to an uninterrupted run's. A point whose worker died mid-run
is computed again elsewhere; that is allowed, as it is stored once.

Points are tiny (N = 14 links, 5 periods, ~0.05 s) so the file runs in well under 90 s on
two cores.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import magfil
from magfil.sweep import PointStore, StoreError, SweepConfig, load_config, open_results, run_sweep

try:
    import distributed
except ImportError:  # the tests that need it are skipped; the missing-extra test still runs
    distributed = None

needs_dask = pytest.mark.skipif(
    distributed is None, reason="dask[distributed] is not installed (pip install magfil[dask])"
)

START_TIMEOUT = 60.0  # s to start the scheduler or a worker on a loaded machine
SWEEP_TIMEOUT = 120.0  # s for one small sweep, killed or not
POLL = 0.01  # s between looks at the store
QUIET = 1.5  # s with no change in the store: what a killed client left has been written
KILL_AFTER = 4  # records stored before something is killed

# 10 x 3 = 30 points, ~0.05 s each: long enough to be killed mid-way, short enough to wait.
TOML = """
name = "dist"
periods = 5
samples_per_period = 8
[grid]
sperm_number = {start = 1.0, stop = 5.5, num = 10}
m0_fraction = [0.1, 0.3, 0.5]
[fixed]
n_links = 14
polarity = "opposite"
"""


def write_config(folder: Path, output: str = "run.nc") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "dist.toml"
    path.write_text(textwrap.dedent(TOML) + f'[output]\npath = "{output}"\n')
    return path


def config_in(folder: Path) -> SweepConfig:
    return load_config(write_config(folder))


def records_in(config: SweepConfig) -> list[Path]:
    root = config.store_path
    return sorted(p for p in root.iterdir() if not p.name.startswith(".")) if root.is_dir() else []


def temp_files_in(config: SweepConfig) -> list[Path]:
    root = config.store_path
    return sorted(p for p in root.iterdir() if p.name.startswith(".")) if root.is_dir() else []


def temp_pid(path: Path) -> int:
    """The writer's pid in a temporary name ``.<key>.json.<host>.<pid>.<random>.tmp``."""
    return int(path.name.split(".")[-3])


def wait_until(condition, timeout: float, what: str, interval: float = POLL):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(interval)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what}")


def wait_quiet(config: SweepConfig, timeout: float = 30.0) -> dict[str, tuple[int, bytes]]:
    """The store's records once nothing has changed in it for ``QUIET`` seconds."""

    def snapshot():
        return {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in records_in(config)}

    deadline = time.monotonic() + timeout
    last, since = snapshot(), time.monotonic()
    while time.monotonic() < deadline:
        time.sleep(0.1)
        now = snapshot()
        if now != last:
            last, since = now, time.monotonic()
        elif time.monotonic() - since >= QUIET:
            return now
    raise AssertionError(f"the store {config.store_path} kept changing for {timeout:g} s")


def assert_same_results(ds, reference) -> None:
    """D to round-off (<= 1e-12 relative), status and mode exactly."""
    assert list(ds["status"].values.ravel()) == list(reference["status"].values.ravel())
    assert list(ds["mode"].values.ravel()) == list(reference["mode"].values.ravel())
    np.testing.assert_allclose(ds["D"].values, reference["D"].values, rtol=1e-12, atol=0)


def assert_exactly_once(config: SweepConfig, reference, killed_pids=()) -> None:
    expected = {f"{point_key}.json" for point_key in _keys(config)}
    assert {p.name for p in records_in(config)} == expected  # one record per point, nothing else
    leftovers = [p for p in temp_files_in(config) if temp_pid(p) not in killed_pids]
    assert leftovers == [], leftovers
    assert_same_results(open_results(config.output), reference)


def _keys(config: SweepConfig) -> list[str]:
    from magfil.sweep.store import point_key

    return [point_key(p.params, p.periods, config.samples_per_period, config.solver) for p in config.points()]


def cli(*args: str, cwd: Path, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "magfil.cli", *args],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, to SIGKILL it whole
        **kwargs,
    )


def kill_group(proc: subprocess.Popen) -> list[int]:
    """SIGKILL ``proc`` and everything it started; returns their pids."""
    import psutil  # a dependency of distributed

    try:
        pids = [proc.pid] + [c.pid for c in psutil.Process(proc.pid).children(recursive=True)]
    except psutil.NoSuchProcess:
        pids = [proc.pid]
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)
    for pid in pids:  # a child that left the group
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.kill(pid, signal.SIGKILL)
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=10)
    return pids


# ---------------------------------------------------------------------- the cluster
class LocalDaskCluster:
    """A scheduler and worker processes on 127.0.0.1, as a user would start them by hand."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.workers: list[subprocess.Popen] = []
        self._all: list[subprocess.Popen] = []
        info = folder / "scheduler.json"
        self.scheduler = self._start(
            "scheduler",
            "distributed.cli.dask_scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(info),
        )

        def address():
            if self.scheduler.poll() is not None:
                raise AssertionError(f"the scheduler exited: {self.log('scheduler')}")
            with contextlib.suppress(FileNotFoundError, json.JSONDecodeError):
                return json.loads(info.read_text())["address"]
            return None

        self.address = wait_until(address, START_TIMEOUT, "the Dask scheduler", interval=0.1)
        assert self.address.startswith("tcp://127.0.0.1:")

    def _start(self, name: str, module: str, *args: str) -> subprocess.Popen:
        log = open(self.folder / f"{name}.log", "w")  # noqa: SIM115 - closed with the process
        proc = subprocess.Popen(
            [sys.executable, "-m", module, *args],
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        log.close()
        self._all.append(proc)
        return proc

    def log(self, name: str) -> str:
        return (self.folder / f"{name}.log").read_text()[-2000:]

    def start_worker(self) -> subprocess.Popen:
        name = f"worker{len(self._all)}"
        proc = self._start(
            name,
            "distributed.cli.dask_worker",
            self.address,
            "--nthreads",
            "1",
            "--nworkers",
            "1",
            "--host",
            "127.0.0.1",
            "--no-dashboard",
            "--name",
            name,
            "--local-directory",
            str(self.folder / name),
            "--death-timeout",
            "30",  # a worker whose scheduler is gone exits on its own
        )
        self.workers.append(proc)
        return proc

    def ensure_workers(self, n: int) -> None:
        """Start workers until ``n`` live ones are connected to the scheduler."""
        self.workers = [w for w in self.workers if w.poll() is None]
        while len(self.workers) < n:
            self.start_worker()
        with distributed.Client(self.address, timeout=START_TIMEOUT) as client:
            client.wait_for_workers(n, timeout=START_TIMEOUT)
            wait_until(
                lambda: len(client.nthreads()) == n,
                START_TIMEOUT,
                f"{n} workers exactly",
                interval=0.1,
            )

    def close(self) -> None:
        for proc in reversed(self._all):
            if proc.poll() is None:
                kill_group(proc)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    if distributed is None:
        pytest.skip("dask[distributed] is not installed (pip install magfil[dask])")
    folder = tmp_path_factory.mktemp("dask")
    cluster = LocalDaskCluster(folder)
    try:
        cluster.ensure_workers(2)
        yield cluster
    finally:
        cluster.close()


@pytest.fixture
def two_workers(cluster):
    cluster.ensure_workers(2)
    return cluster


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted sweep, computed in this process."""
    return run_sweep(config_in(tmp_path_factory.mktemp("reference")), workers=1, progress=False)


# ---------------------------------------------------------------------- reproducibility
@needs_dask
def test_the_same_points_give_the_same_D_in_process_in_a_pool_and_on_dask(tmp_path, two_workers, reference):
    serial = load_config(write_config(tmp_path / "serial"))
    run_sweep(serial, workers=1, progress=False)
    pooled = run_sweep(config_in(tmp_path / "pool"), workers=2, progress=False)
    on_cluster_config = config_in(tmp_path / "dask")
    on_cluster = run_sweep(on_cluster_config, scheduler=two_workers.address, progress=False)
    # The CLI's --workers starts a local Dask cluster of its own.
    local_cfg = write_config(tmp_path / "local-dask")
    proc = cli("sweep", str(local_cfg), "--workers", "2", "--no-progress", cwd=tmp_path)
    out, err = proc.communicate(timeout=SWEEP_TIMEOUT)
    assert proc.returncode == 0, err
    assert out.strip() == f"30 points, 0 failed -> {local_cfg.parent / 'run.nc'}"
    local_dask = open_results(local_cfg.parent / "run.nc")
    for ds in (pooled, on_cluster, local_dask):
        assert_same_results(ds, reference)
    # In fact bitwise equal: the same code on the same machine, whoever runs it.
    assert np.array_equal(on_cluster["D"].values, reference["D"].values)

    # Every record says what was computed, with what, where, by whom and how long it took.
    store = PointStore(on_cluster_config.store_path)
    worker_pids = set()
    for key in _keys(on_cluster_config):
        record = store.read(key)
        assert record.version == magfil.__version__ and record.solver == on_cluster_config.solver
        assert record.hostname == socket.gethostname() and record.wall_seconds > 0 and record.nfev > 0
        assert record.worker.startswith("tcp://127.0.0.1:") and record.pid != os.getpid()
        worker_pids.add(record.pid)
        data = json.loads(store.path_of(key).read_text())
        assert {"params", "periods", "solver", "version", "hostname", "pid", "worker", "wall_seconds"} <= set(
            data
        )
    assert 1 <= len(worker_pids) <= 2
    assert {PointStore(serial.store_path).read(k).worker for k in _keys(serial)} == {""}


# ---------------------------------------------------------------------- killed processes
@needs_dask
def test_a_worker_killed_mid_sweep_loses_and_doubles_nothing(tmp_path, two_workers, reference):
    import psutil

    config = config_in(tmp_path)
    victim = two_workers.workers[0]
    victim_pids = {victim.pid} | {c.pid for c in psutil.Process(victim.pid).children(recursive=True)}
    killed: dict = {}

    def victim_is_busy():
        # Kill it once it has stored a point of its own, so that it is killed working.
        records = records_in(config)
        if len(records) < KILL_AFTER:
            return False
        with contextlib.suppress(OSError, ValueError):  # a record renamed away meanwhile
            return any(json.loads(p.read_text())["pid"] in victim_pids for p in records)
        return False

    def kill_when_started():
        try:
            wait_until(victim_is_busy, SWEEP_TIMEOUT, "a record from the worker to kill")
            killed["at"] = len(records_in(config))
            killed["pids"] = kill_group(victim)
        except AssertionError as exc:  # reported by the main thread
            killed["error"] = exc

    watcher = threading.Thread(target=kill_when_started, daemon=True)
    watcher.start()
    ds = run_sweep(config, scheduler=two_workers.address, progress=False)
    watcher.join(timeout=30)
    assert "error" not in killed, killed.get("error")
    assert victim.poll() is not None, "the worker was not killed"
    assert killed["at"] < config.n_points, "the sweep was over before the worker was killed"

    assert (ds["status"] == "ok").all()
    assert_exactly_once(config, reference, killed_pids=killed["pids"])
    # The rest were computed by the worker still alive. (A point the victim had stored but
    # not yet handed back may have been computed again there and rewritten, identically.)
    store = PointStore(config.store_path)
    by_pid = {store.read(k).pid for k in _keys(config)}
    assert by_pid - set(killed["pids"]), by_pid


@needs_dask
def test_the_workers_store_the_records_they_compute(tmp_path, two_workers, reference, monkeypatch):
    """With the client storing nothing, the store still fills: a dead client loses nothing."""
    from magfil.sweep import runner

    monkeypatch.setattr(runner, "_store_received", lambda store, record, on_worker: None)
    config = config_in(tmp_path)
    scheduler_file = two_workers.folder / "scheduler.json"  # what dask scheduler --scheduler-file wrote
    run_sweep(config, scheduler=str(scheduler_file), progress=False)
    store = PointStore(config.store_path)
    assert len(records_in(config)) == config.n_points
    assert all(store.read(k).worker.startswith("tcp://127.0.0.1:") for k in _keys(config))
    assert_same_results(open_results(config.output), reference)


@needs_dask
def test_a_client_killed_mid_sweep_resumes_with_only_the_missing_points(tmp_path, two_workers, reference):
    path = write_config(tmp_path)
    config = load_config(path)
    args = ("sweep", str(path), "--scheduler", two_workers.address, "--no-progress")
    client = cli(*args, cwd=tmp_path)
    try:

        def started():
            if client.poll() is not None:
                raise AssertionError(f"the client exited early: {client.stderr.read()}")
            return len(records_in(config)) >= KILL_AFTER

        wait_until(started, SWEEP_TIMEOUT, "the first records")
    finally:
        killed_pids = kill_group(client)
    # What was running on the workers finishes and is stored there, with no client to tell.
    before = wait_quiet(config)
    assert KILL_AFTER <= len(before) < config.n_points, len(before)
    assert not config.output.exists()

    rerun = cli(*args, cwd=tmp_path)
    out, err = rerun.communicate(timeout=SWEEP_TIMEOUT)
    assert rerun.returncode == 0, err
    assert out.strip() == f"{config.n_points} points, 0 failed -> {config.output}"

    after = {p.name: (p.stat().st_mtime_ns, p.read_bytes()) for p in records_in(config)}
    # Only the missing points ran: every record already there is untouched, byte for byte.
    assert {name: after[name] for name in before} == before
    assert len(after) == config.n_points
    assert_exactly_once(config, reference, killed_pids=killed_pids)


# ---------------------------------------------------------------------- errors
@needs_dask
def test_a_foreign_file_in_the_store_is_named_before_connecting(tmp_path):
    config = config_in(tmp_path)
    config.store_path.mkdir()
    (config.store_path / "results.csv").write_text("D\n0.1\n")
    start = time.monotonic()
    with pytest.raises(StoreError, match="results.csv"):
        run_sweep(config, scheduler="tcp://127.0.0.1:9", progress=False)
    assert time.monotonic() - start < 5  # no connection was attempted


def _closed_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@needs_dask
def test_an_unreachable_scheduler_is_one_line_and_exit_1(tmp_path):
    path = write_config(tmp_path)
    address = f"tcp://127.0.0.1:{_closed_port()}"
    start = time.monotonic()
    proc = cli("sweep", str(path), "--scheduler", address, "--no-progress", cwd=tmp_path)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and address in lines[0] and "within 10 s" in lines[0], err
    assert time.monotonic() - start < 40  # bounded by the connect timeout, not hanging
    assert not load_config(path).store_path.exists()


@pytest.mark.parametrize("flag", [("--scheduler", "tcp://127.0.0.1:8786"), ("--workers", "2")])
def test_dask_flags_without_dask_say_how_to_install_it(tmp_path, flag):
    path = write_config(tmp_path)
    code = (
        "import sys; sys.modules['distributed'] = None; sys.modules['dask'] = None\n"
        "from magfil.cli import main\n"
        f"sys.exit(main(['sweep', {str(path)!r}, {flag[0]!r}, {flag[1]!r}]))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and flag[0] in lines[0] and "pip install magfil[dask]" in lines[0], proc.stderr

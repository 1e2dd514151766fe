"""``mddpg-train -m ... hydra/launcher=ray`` on Ray instances on this machine.

Two routes: joining an instance the test starts with ``ray start --head`` (as on a cluster,
where ``ray start`` runs on every node), and the launcher's own instance (``address: null``
with no instance around). Every Ray address stays on the loopback interface
(``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` makes Ray use 127.0.0.1 for this node), Ray sends no
usage statistics, and its session files go to a temporary folder removed afterwards. Ray
2.61 starts with token authentication on and ``ray start`` refuses to run without a token:
each test makes one in its temporary folder (``RAY_AUTH_TOKEN_PATH``, for the head and the
sweep), so nothing is written to ``~/.ray``.
"""

from __future__ import annotations

import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from .conftest import Sweep, check_runs, need, numbers, run_sweep

RAY_ENV = {"RAY_USAGE_STATS_ENABLED": "0", "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}
READY = "This command will now block forever"  # `ray start --block`, once the head is up


@pytest.fixture
def ray_temp() -> Iterator[str]:
    """A short folder for Ray's session files (its socket paths must stay < 108 characters)."""
    folder = tempfile.mkdtemp(prefix="mddpg-ray-", dir="/tmp")
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture
def ray_env(tmp_path: Path) -> dict[str, str]:
    """:data:`RAY_ENV` plus this test's own authentication token (a file only it reads)."""
    token = tmp_path / "ray_auth_token"
    token.write_text(secrets.token_hex(32))
    token.chmod(0o600)
    return {**RAY_ENV, "RAY_AUTH_TOKEN_PATH": str(token)}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def ray_head(tmp_path: Path, ray_temp: str, ray_env: dict[str, str]) -> Iterator[str]:
    """A Ray head node with 2 CPUs on 127.0.0.1, started for the test in ``<tmp>/head`` and
    stopped after it (SIGTERM to its ``ray start --block``, which stops the Ray processes it
    started); yields its address."""
    need("hydra_plugins.hydra_ray_launcher", "hydra-ray-launcher")
    port = free_port()
    cwd = tmp_path / "head"
    cwd.mkdir()
    log = tmp_path / "ray_head.log"
    with log.open("w") as out:
        head = subprocess.Popen(
            [
                str(Path(sys.executable).with_name("ray")),
                *("start", "--head", "--block", "--disable-usage-stats"),
                *("--node-ip-address=127.0.0.1", f"--port={port}", "--num-cpus=2"),
                *("--include-dashboard=false", f"--temp-dir={ray_temp}"),
            ],
            cwd=cwd,
            stdout=out,
            stderr=subprocess.STDOUT,
            env={**os.environ, **ray_env},
            start_new_session=True,
        )
    try:
        deadline = time.monotonic() + 90
        while READY not in log.read_text():
            if head.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"ray start --head did not come up:\n{log.read_text()[-3000:]}")
            time.sleep(0.5)
        yield f"127.0.0.1:{port}"
    finally:
        head.send_signal(signal.SIGTERM)
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)
            head.wait()


def same_numbers_as_joblib(runs: dict[int, Path], joblib_sweep: tuple[Sweep, dict]) -> None:
    _, joblib_runs = joblib_sweep
    for seed in runs:
        assert numbers(runs[seed]) == numbers(joblib_runs[seed])


@pytest.mark.slow
def test_ray_sweep_on_an_instance_started_by_ray_start(
    tmp_path: Path, ray_head: str, ray_env: dict[str, str], joblib_sweep: tuple[Sweep, dict]
) -> None:
    # as on a cluster: Ray's workers write where `ray start` ran unless the folder is absolute
    cwd = tmp_path / "driver"
    cwd.mkdir()
    sweep = run_sweep(
        cwd,
        "hydra/launcher=ray",
        f"hydra.launcher.ray.init.address={ray_head}",
        f"hydra.sweep.dir={cwd}/multirun/train/fig",
        env={**ray_env, "RAY_ADDRESS": ""},
        timeout=300,
    )
    runs = check_runs(sweep)  # the jobs ran in Ray's worker processes
    assert not (tmp_path / "head" / "multirun").exists()
    assert f"Connecting to existing Ray cluster at address: {ray_head}" in sweep.stderr
    assert "(_run_job pid=" in sweep.stdout  # Ray's prefix of its workers' output
    same_numbers_as_joblib(runs, joblib_sweep)


@pytest.mark.slow
def test_ray_sweep_on_the_launchers_own_instance(
    tmp_path: Path, ray_temp: str, ray_env: dict[str, str], joblib_sweep: tuple[Sweep, dict]
) -> None:
    need("hydra_plugins.hydra_ray_launcher", "hydra-ray-launcher")
    sweep = run_sweep(
        tmp_path,
        "hydra/launcher=ray",
        "+hydra.launcher.ray.init.num_cpus=2",
        "+hydra.launcher.ray.init.include_dashboard=false",
        f"+hydra.launcher.ray.init._temp_dir={ray_temp}",
        env={**ray_env, "RAY_ADDRESS": ""},
        timeout=300,
    )
    runs = check_runs(sweep)
    assert "Started a local Ray instance." in sweep.stderr
    same_numbers_as_joblib(runs, joblib_sweep)

"""``mddpg-virtual-robot`` from the command line (``python -m mddpg.robot.app``, what the
script entry runs): it serves on 127.0.0.1 and refuses config mistakes in one line."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from mddpg.config import compose_plain
from mddpg.robot import RobotLink
from mddpg.robot.app import VirtualRobotAppSchema
from mddpg.schema import validate

CMD = [sys.executable, "-m", "mddpg.robot.app"]


def test_the_command_serves_a_link(tmp_path: Path) -> None:
    proc = subprocess.Popen(
        [*CMD, "task=dual_peg_robot", "port=0", "latency=0", "duration=20", "log_requests=true"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    try:
        assert proc.stdout is not None
        first = proc.stdout.readline()
        m = re.match(r"virtual robot on (127\.0\.0\.1):(\d+) \(protocol mddpg 1\): task "
                     r"dual_peg_robot, latency 0 s", first)  # fmt: skip
        assert m, first + (proc.stderr.read() if proc.poll() is not None else "")
        with RobotLink(m[1], int(m[2]), timeout=2.0, heartbeat=0) as link:
            state = link.move([0.0, 0.0, -0.06, 0.0, 0.0, 0.0])
            assert state.finite and link.server.kind == "virtual"
        assert proc.stdout.readline().startswith("<- HELLO")
    finally:
        proc.terminate()  # our own child, by its handle
        proc.wait(timeout=10)
    assert not any(tmp_path.iterdir())  # nothing written to the working directory


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("latency=-1", "latency: found the number -1; allowed: a number >= 0"),
        ("faults.delay.p=2", "faults.delay.p: found the number 2; allowed: a number <= 1"),
        ("faults.dleay.p=1", "faults.dleay: unknown key; allowed: seed, drop_request, "
         "drop_reply, delay, truncate, garbage, nan_force, spike_force, disconnect (did you "
         "mean 'delay'?)"),
        ("task=dual_pg", "task=dual_pg: no such option"),
        ("port=70000", "port: found the number 70000; allowed: a number <= 65535"),
    ],
)  # fmt: skip
def test_config_mistakes_are_one_line(
    override: str, message: str, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from mddpg.robot.app import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["mddpg-virtual-robot", override])
    with pytest.raises(SystemExit) as exc:
        main()
    text = str(exc.value.code)
    assert text.startswith("error: ") and message in text and "\n" not in text, text


def test_a_mistake_exits_with_code_1_and_one_line(tmp_path: Path) -> None:
    result = subprocess.run(
        [*CMD, "host=0.0.0.0"], capture_output=True, text=True, timeout=60, cwd=tmp_path
    )
    assert result.returncode == 1 and result.stdout == ""
    assert result.stderr.strip() == (
        "error: conf/virtual_robot.yaml with overrides host=0.0.0.0: host: found the text "
        "'0.0.0.0'; allowed: 127.0.0.1 (the virtual robot serves the loopback interface only)"
    )


def test_the_shipped_config_is_valid_and_matches_the_schema_defaults() -> None:
    plain = compose_plain("virtual_robot")
    app = validate(VirtualRobotAppSchema, plain, "conf/virtual_robot.yaml")
    assert app.host == "127.0.0.1" and app.latency == 1.1  # the paper's step time
    assert app.faults.active() == []
    defaults = VirtualRobotAppSchema(task={})
    for key in ("port", "latency", "time_scale", "seed", "watchdog", "limits", "home", "faults"):
        assert getattr(app, key) == getattr(defaults, key), key

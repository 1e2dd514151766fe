"""The wheel: built from the sdist, installed into a fresh virtual environment, every command run
from an empty directory (no checkout on the path).

The source tree is copied (so a build never touches the checkout), an sdist is built from the
copy and the wheel from the unpacked sdist (what ``python -m build`` does), offline, with the
setuptools of this environment. The fresh environment gets the wheel without its dependencies
and a ``.pth`` line naming this environment's site-packages, so torch & co. import from here;
a plain path line runs none of this environment's ``.pth`` hooks, so the editable checkout is
not importable there (checked).
"""

from __future__ import annotations

import csv
import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
IGNORE = shutil.ignore_patterns(
    ".venv",
    ".git",
    "outputs",
    "multirun",
    "build",
    "dist",
    "*.egg-info",
    "__pycache__",
    ".pytest_cache",
    ".hypothesis",
    ".ruff_cache",
    "_shipped",
)
TIMEOUT = 180  # s per command


@dataclass(frozen=True)
class Installed:
    """A fresh virtual environment holding the wheel."""

    venv: Path
    wheel: Path
    sdist: Path

    @property
    def python(self) -> Path:
        return self.venv / "bin" / "python"

    def script(self, name: str) -> str:
        return str(self.venv / "bin" / name)

    def env(self) -> dict[str, str]:
        env = {
            k: v
            for k, v in os.environ.items()
            if k not in ("MDDPG_CONFIG_PATH", "PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")
        }
        env["PATH"] = f"{self.venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
        env["MPLBACKEND"] = "Agg"
        return env


def _run(args: list[str], cwd: Path, env: dict[str, str] | None = None, ok: bool = True):
    out = subprocess.run(
        args, cwd=cwd, env=env, capture_output=True, text=True, timeout=TIMEOUT, check=False
    )
    if ok:
        tail = f"{out.stdout[-3000:]}\n{out.stderr[-3000:]}"
        assert out.returncode == 0, f"{' '.join(args)} failed:\n{tail}"
    return out


def _build(hook: str, project: Path, dist: Path) -> Path:
    code = f"from setuptools import build_meta as b; print(b.{hook}({str(dist)!r}))"
    out = _run([sys.executable, "-c", code], cwd=project)
    return dist / out.stdout.strip().splitlines()[-1]


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    base = tmp_path_factory.mktemp("wheel")
    source, dist = base / "source", base / "dist"
    shutil.copytree(ROOT, source, ignore=IGNORE)
    sdist = _build("build_sdist", source, dist)
    with tarfile.open(sdist) as tar:
        tar.extractall(base / "unpacked", filter="data")
    (unpacked,) = (base / "unpacked").iterdir()
    wheel = _build("build_wheel", unpacked, dist)

    venv = base / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], cwd=base)
    python = venv / "bin" / "python"
    _run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps"]
        + ["--no-index", str(wheel)],
        cwd=base,
    )
    site = _run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"], base)
    parent = {sysconfig.get_path("purelib"), sysconfig.get_path("platlib")}
    (Path(site.stdout.strip()) / "_mddpg_test_parent.pth").write_text("\n".join(sorted(parent)))
    return Installed(venv=venv, wheel=wheel, sdist=sdist)


@pytest.fixture
def empty(tmp_path: Path) -> Path:
    work = tmp_path / "work"
    work.mkdir()
    return work


def _shipped_names() -> list[str]:
    return sorted(
        p.relative_to(ROOT).as_posix()
        for folder in ("conf", "rules")
        for p in (ROOT / folder).rglob("*.yaml")
    )


def test_wheel_and_sdist_hold_the_shipped_folders(installed: Installed) -> None:
    names = set(zipfile.ZipFile(installed.wheel).namelist())
    shipped = _shipped_names()
    assert "conf/train.yaml" in shipped and "rules/reward/paper.yaml" in shipped
    assert {f"mddpg/_shipped/{n}" for n in shipped} <= names
    assert "hydra_plugins/mddpg_searchpath/mddpg_searchpath.py" in names
    assert "hydra_plugins/__init__.py" not in names  # a namespace shared with other plugins
    entry = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    scripts = zipfile.ZipFile(installed.wheel).read(entry).decode()
    assert "mddpg-init = mddpg.scaffold:main" in scripts
    with tarfile.open(installed.sdist) as tar:
        members = {m.split("/", 1)[1] for m in tar.getnames() if "/" in m}
    assert set(shipped) <= members
    assert {"setup.py", "MANIFEST.in", "pyproject.toml"} <= members


def test_installed_package_is_the_wheel(installed: Installed, empty: Path) -> None:
    code = (
        "import json, mddpg, hydra_plugins.mddpg_searchpath as h\n"
        "from mddpg import resources\n"
        "print(json.dumps([mddpg.__file__, h.__file__, str(resources.shipped_root()),"
        " [str(d) for d in resources.config_dirs()]]))"
    )
    out = _run([str(installed.python), "-c", code], empty, installed.env())
    package, plugin, shipped, dirs = json.loads(out.stdout)
    venv = str(installed.venv)
    assert package.startswith(venv) and plugin.startswith(venv)
    assert shipped.startswith(venv) and shipped.endswith("mddpg/_shipped")
    assert dirs == [f"{shipped}/conf"]
    assert not package.startswith(str(ROOT / "mddpg"))


def test_train_from_an_empty_dir(installed: Installed, empty: Path) -> None:
    args = [installed.script("mddpg-train"), "train.episodes=3", "train.progress=false"]
    _run(args + ["eval.episodes=2"], empty, installed.env())
    assert [p.name for p in empty.iterdir()] == ["outputs"]  # nothing else in the working dir
    (run,) = (empty / "outputs" / "train").iterdir()
    with open(run / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["episode"]) for r in rows] == [0, 1, 2]
    assert (run / "checkpoint.pt").is_file()
    config = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())
    assert config["train"]["episodes"] == 3
    assert config["task"]["name"] == "dual_peg"


def test_plot_rules_from_an_empty_dir(installed: Installed, empty: Path) -> None:
    out = _run([installed.script("mddpg-plot-rules")], empty, installed.env())
    (run,) = (empty / "outputs" / "plot_rules").iterdir()
    files = {p.name for p in run.iterdir()}
    assert {"set_reward.png", "set_reward.csv", "membership_depth.png"} <= files
    assert f"{installed.venv}" in out.stdout + out.stderr  # names the shipped table it used


def test_loaders_by_name_from_an_empty_dir(installed: Installed, empty: Path) -> None:
    code = (
        "import json, gymnasium, mddpg\n"
        "from mddpg.fuzzy import load_rule_system\n"
        "r = load_rule_system('reward/paper')\n"
        "x = {'depth': 12.0, 'dz': 1.5, 'force': 20.0, 'moment': 0.4}\n"
        "env = gymnasium.make('mddpg/PegInHole-v0', task='dual_peg')\n"
        "obs, info = env.reset(seed=0)\n"
        "print(json.dumps({'inputs': list(r.inputs), 'r2': float(r.evaluate(x)),"
        " 'obs': len(obs), 'task': env.unwrapped.task.name, 'file': mddpg.__file__}))"
    )
    out = _run([str(installed.python), "-c", code], empty, installed.env())
    got = json.loads(out.stdout.strip().splitlines()[-1])
    from mddpg.config import RULES_DIR
    from mddpg.fuzzy import load_rule_system

    expected = float(
        load_rule_system(RULES_DIR / "reward" / "paper.yaml").evaluate(
            {"depth": 12.0, "dz": 1.5, "force": 20.0, "moment": 0.4}
        )
    )
    assert got["inputs"] == ["depth", "dz", "force", "moment"]
    assert got["r2"] == pytest.approx(expected, abs=1e-12)
    assert -1.0 <= got["r2"] < 0.0
    assert got["obs"] == 12 and got["task"] == "dual_peg"
    assert got["file"].startswith(str(installed.venv))


def test_init_then_a_user_task_and_table(installed: Installed, empty: Path) -> None:
    env = installed.env()
    out = _run([installed.script("mddpg-init")], empty, env)
    assert out.stdout.startswith(f"mddpg-init: wrote {len(_shipped_names())} files into .:")
    for name in _shipped_names():
        assert (empty / name).read_bytes() == (ROOT / name).read_bytes()
    again = _run([installed.script("mddpg-init")], empty, env, ok=False)
    assert again.returncode == 1
    assert again.stderr.strip().endswith("already exist; nothing written (--force overwrites)")

    task = (empty / "conf/task/dual_peg.yaml").read_text()
    task = task.replace("name: dual_peg", "name: my_task")
    task = re.sub(r"(?m)^(\s*k_max:\s*)50\b", r"\g<1>7", task)
    (empty / "conf/task/my_task.yaml").write_text(task)
    table = (empty / "rules/reward/paper.yaml").read_text()
    table = re.sub(r"(?m)^description: .*$", "description: my own table", table)
    (empty / "rules/reward/mine.yaml").write_text(table)

    info = _run([installed.script("mddpg-train"), "--info", "searchpath"], empty, env)
    rows = [ln.split("|")[1:3] for ln in info.stdout.splitlines() if "://" in ln]
    order = [(p.strip(), s.strip()) for p, s in rows]
    here = empty.resolve()
    shipped = installed.venv.resolve()
    assert [p for p, _ in order] == [
        "hydra", "mddpg-user", "main", "mddpg-rules", "mddpg-rules", "schema"
    ]  # fmt: skip
    assert order[1][1] == f"file://{here}/conf"
    assert order[2][1].startswith(f"file://{shipped}") and order[2][1].endswith("_shipped/conf")
    assert order[3][1] == f"mddpg-rules://{here}/rules"
    assert order[4][1].startswith(f"mddpg-rules://{shipped}")

    args = [installed.script("mddpg-train"), "task=my_task", "rules/reward@reward_rules=mine"]
    _run(args + ["train.episodes=2", "train.progress=false", "eval.episodes=1"], empty, env)
    (run,) = (empty / "outputs" / "train").iterdir()
    config = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())
    assert config["task"]["name"] == "my_task"
    assert config["task"]["episode"]["k_max"] == 7
    assert config["reward_rules"]["description"] == "my own table"
    with open(run / "metrics.csv", newline="") as f:
        assert [int(r["episode"]) for r in csv.DictReader(f)] == [0, 1]

    plot = [installed.script("mddpg-plot-rules"), "rules=reward/mine", "--cfg", "job"]
    job = _run(plot, empty, env)  # composes as the plot would, without plotting
    assert yaml.safe_load(job.stdout)["rules"]["description"] == "my own table"
    code = (
        "import json, gymnasium, mddpg\n"
        "from mddpg.fuzzy import load_rule_system\n"
        "env = gymnasium.make('mddpg/PegInHole-v0', task='my_task')\n"
        "print(json.dumps([env.unwrapped.task.name, load_rule_system('reward/mine').source]))"
    )
    out = _run([str(installed.python), "-c", code], empty, env)
    name, source = json.loads(out.stdout.strip().splitlines()[-1])
    assert name == "my_task" and source.endswith("rules/reward/mine.yaml")

    shadow = (empty / "rules/reward/paper.yaml").read_text()
    shadow = re.sub(r"(?m)^description: .*$", "description: shadowed paper", shadow)
    (empty / "rules/reward/paper.yaml").write_text(shadow)
    at = "at={depth: 10, dz: 1.2, force: 20, moment: 0.5}"
    out = _run([installed.script("mddpg-eval-rules"), at], empty, env)
    assert "shadowed paper" in out.stdout  # the user's copy replaces the shipped table

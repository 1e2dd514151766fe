"""The compiled mount solve (numba, :mod:`mddpg.envs._mount_jit`) against the numpy reference
(:func:`mddpg.envs.compliance.solve_batch`, :func:`~mddpg.envs.compliance.solve_one`), and how
the implementation is chosen (issue 8, item 6)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mddpg.control import PForceController
from mddpg.envs import BatchedPegInHole, load_task
from mddpg.envs import compliance as C
from mddpg.envs.compliance import make_mount_solver, mount_solver_kind, solve_one
from mddpg.envs.gym_env import PegInHoleEnv

pytest.importorskip("numba")

COMPLIANT = {  # as bench/env.py's COMPLIANT: the compliant dual_peg of the speed figures
    "contact.mount": {
        "stiffness": {"x": 50.0, "y": 50.0, "z": 20.0, "rx": 20.0, "ry": 20.0, "rz": 20.0}
    },
    "contact.axial_stiffness": 100.0,
}
CASES = [
    ("dual_peg_robot", "search", "paper_robot"),
    ("dual_peg_robot", "robustness", "paper_robot"),
    ("dual_peg", "random", "paper_sim"),
    ("dual_peg", "robustness", "paper_sim"),
]
FLOATS = ("d", "wrench", "depths", "residual")
EXACT = ("now_in", "converged", "iters")


def _task(name: str):
    return load_task(name, **(COMPLIANT if name == "dual_peg" else {}))


def _reference_steps(name: str, start: str, controller: str, n: int, revise: float, seed: int):
    """Every step's solve inputs and the numpy reference's result, over whole episodes of the
    P controller (``revise`` > 0: plus random revisions of that fraction of the bounds)."""
    task = _task(name)
    sim = BatchedPegInHole(task, PForceController(controller), n, seed=seed, mount_solver="numpy")
    steps = []
    solve = sim.solver.batch

    def record(*args):
        out = solve(*args)
        steps.append(([np.array(a) for a in args], out))
        return out

    sim.solver.batch = record
    sim.reset(mode=start)
    rng = np.random.default_rng(seed)
    for _ in range(task.k_max):
        sim.step(rng.uniform(-1.0, 1.0, (n, 6)) * sim.action_map.high * revise)
    return sim, steps


@pytest.mark.parametrize(("name", "start", "controller"), CASES)
@pytest.mark.parametrize("revise", [0.0, 0.5])
def test_the_compiled_solve_equals_the_numpy_reference(
    name: str, start: str, controller: str, revise: float
) -> None:
    """Batches of 48 environments through whole episodes (P controller, with and without random
    revisions): deflection, wrench, depths and residual to 1e-9, the contact stiffness to 1e-9
    of its largest entry, "in the hole", converged and the count of evaluations exactly; the
    one-environment paths likewise on a sample."""
    sim, steps = _reference_steps(name, start, controller, 48, revise, seed=3)
    compiled = make_mount_solver(sim.mount, sim.geom.batch, sim.geom.pegs, "compiled")
    iters = []
    for args, ref in steps:
        out = compiled.batch(*args)
        for field in FLOATS:
            a, b = getattr(out, field), getattr(ref, field)
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9, err_msg=field)
        for field in EXACT:
            assert np.array_equal(getattr(out, field), getattr(ref, field)), field
        scale = max(np.abs(ref.stiffness).max(), 1.0)
        np.testing.assert_allclose(out.stiffness, ref.stiffness, rtol=0, atol=1e-9 * scale)
        iters.append(ref.iters)
    iters = np.concatenate(iters)
    assert iters.max() >= 2  # Newton steps were taken, not only first evaluations
    for args, _ in steps[::9]:
        xc, d, S, ex, was_in = args
        for j in range(0, xc.shape[0], 12):
            Sj = S[:, :, j] if S[:, :, j].any() else None
            one = (xc[j].tolist(), d[j].tolist(), Sj, ex[j].tolist(), was_in[j].tolist())
            ref = solve_one(sim.mount, sim.geom.pegs, *one)
            out = compiled.one(*one)
            for field in FLOATS:
                np.testing.assert_allclose(getattr(out, field), getattr(ref, field), atol=1e-9)
            assert (out.now_in, out.converged, out.iters) == (ref.now_in, ref.converged, ref.iters)
            assert (out.stiffness is None) == (ref.stiffness is None)


def _batched_episode(task, kind: str, n: int = 8, seed: int = 5):
    sim = BatchedPegInHole(task, PForceController("paper_robot"), n, seed=seed, mount_solver=kind)
    rows = [sim.reset()[0]]
    for _ in range(task.k_max):
        obs, _, term, trunc, info = sim.step(np.zeros((n, 6)))
        rows.append((obs, term, trunc, info["solve_iters"], info["solve_converged"]))
    return rows


def test_whole_noisy_episodes_agree_in_both_front_ends() -> None:
    """dual_peg_robot with its sensor and action noise: the batched simulator and the one-env
    gymnasium path give the same episodes with either solve (observations to 1e-9, the same
    terminations, solve counts and convergence flags)."""
    task = load_task("dual_peg_robot")
    ref, out = _batched_episode(task, "numpy"), _batched_episode(task, "compiled")
    np.testing.assert_allclose(out[0], ref[0], rtol=0, atol=1e-9)
    for (o, *flags), (r, *rflags) in zip(out[1:], ref[1:], strict=True):
        np.testing.assert_allclose(o, r, rtol=0, atol=1e-9)
        for a, b in zip(flags, rflags, strict=True):
            assert np.array_equal(a, b)
    envs = {
        k: PegInHoleEnv(task, PForceController("paper_robot"), mount_solver=k) for k in C.SOLVERS
    }
    obs = {k: [e.reset(seed=11)[0]] for k, e in envs.items()}
    done = False
    while not done:
        infos = {}
        for k, e in envs.items():
            o, _, term, trunc, infos[k] = e.step(np.zeros(6))
            obs[k].append(o)
            done = term or trunc
        assert infos["numpy"]["solve_iters"] == infos["compiled"]["solve_iters"]
        assert infos["numpy"]["solve_converged"] == infos["compiled"]["solve_converged"]
    np.testing.assert_allclose(obs["compiled"], obs["numpy"], rtol=0, atol=1e-9)
    assert np.array_equal(obs["parallel"], obs["compiled"])


@pytest.mark.slow  # compiles the threaded loop where numba's cache is cold: 10-16 s here
def test_the_parallel_loop_equals_the_serial_one_bit_for_bit() -> None:
    _, steps = _reference_steps("dual_peg_robot", "search", "paper_robot", 150, 0.5, seed=8)
    sim = BatchedPegInHole(load_task("dual_peg_robot"), PForceController(), 1)
    g = sim.geom
    serial = make_mount_solver(sim.mount, g.batch, g.pegs, "compiled")
    parallel = make_mount_solver(sim.mount, g.batch, g.pegs, "parallel")
    for args, _ in steps[::8]:
        for a, b in zip(serial.batch(*args), parallel.batch(*args), strict=True):
            assert np.array_equal(a, b)


def test_a_solver_pickles_after_compiling() -> None:
    """Environments may be sent to worker processes: the solver keeps no module or compiled
    function, only its data."""
    import pickle

    sim = BatchedPegInHole(load_task("dual_peg_robot"), PForceController(), 2, seed=0)
    sim.reset()
    sim.step(np.zeros((2, 6)))
    back = pickle.loads(pickle.dumps(sim.solver))
    assert back.kind == "compiled" and np.array_equal(back._geo, sim.solver._geo)


def test_warm_up_compiles_for_every_task() -> None:
    """After warm_up, a task of any number of pegs steps without compiling again (numba
    compiles per argument types, which do not depend on K)."""
    from mddpg.envs import _mount_jit

    assert C.warm_up() >= 0.0
    before = len(_mount_jit.solve_batch.signatures)
    mount = {"contact.mount": COMPLIANT["contact.mount"]}
    for name in ("single_peg", "triple_peg", "quad_peg"):
        sim = BatchedPegInHole(load_task(name, **mount), PForceController(), 3, seed=0)
        sim.reset()
        sim.step(np.zeros((3, 6)))
        assert sim.solver.kind == "compiled"
    assert len(_mount_jit.solve_batch.signatures) == before == 1


def test_the_compiled_constants_are_the_references() -> None:
    from mddpg.envs import _mount_jit

    pegs = BatchedPegInHole(load_task("dual_peg_robot"), PForceController(), 1).geom.pegs
    assert set(_mount_jit.GEO_FIELDS) == set(vars(pegs[0]))
    assert _mount_jit.GEO_FIELDS[12:16] == ("qx", "qy", "h", "ib")  # indexed by number there
    assert _mount_jit.FREE_STEPS == C.FREE_STEPS


def test_the_solve_is_chosen_by_argument_or_environment(monkeypatch) -> None:
    monkeypatch.delenv(C.SOLVER_ENV, raising=False)
    assert mount_solver_kind() == "compiled"  # numba is installed here
    assert mount_solver_kind("NumPy") == "numpy"
    monkeypatch.setenv(C.SOLVER_ENV, "parallel")
    assert mount_solver_kind() == "parallel"
    assert mount_solver_kind("numpy") == "numpy"  # an argument wins
    sim = BatchedPegInHole(load_task("dual_peg_robot"), PForceController(), 2)
    assert sim.solver.kind == "parallel"
    monkeypatch.setenv(C.SOLVER_ENV, "fast")
    with pytest.raises(RuntimeError) as exc:
        mount_solver_kind()
    msg = str(exc.value)
    assert "MDDPG_MOUNT_SOLVER='fast'" in msg and "allowed: compiled, parallel, numpy" in msg
    with pytest.raises(RuntimeError, match=r"kind='gpu'; allowed: compiled, parallel, numpy"):
        mount_solver_kind("gpu")
    # without numba: the reference by default, a compiled kind refused
    monkeypatch.delenv(C.SOLVER_ENV)
    monkeypatch.setattr(C.importlib.util, "find_spec", lambda name: None)
    assert mount_solver_kind() == "numpy"
    with pytest.raises(RuntimeError, match="kind=compiled: numba is not installed"):
        mount_solver_kind("compiled")


_PROBE = """
import json, sys
import numpy as np
from mddpg.control import PForceController
from mddpg.envs import BatchedPegInHole, load_task
from mddpg.envs.gym_env import PegInHoleEnv
seen = {}
for name in ("dual_peg", "dual_peg_robot"):
    task = load_task(name)
    sim = BatchedPegInHole(task, PForceController(), 4, seed=0)
    env = PegInHoleEnv(task, PForceController())
    sim.reset(); env.reset(seed=0)
    seen[name + " built"] = "numba" in sys.modules
    sim.step(np.zeros((4, 6))); env.step(np.zeros(6))
    seen[name + " stepped"] = "numba" in sys.modules
print(json.dumps(seen))
"""


def test_numba_is_loaded_only_when_a_compliant_task_steps(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k != C.SOLVER_ENV}
    result = subprocess.run(
        [sys.executable, "-c", _PROBE], capture_output=True, text=True, env=env, timeout=300
    )
    assert result.returncode == 0, result.stderr
    seen = json.loads(result.stdout)
    assert seen == {
        "dual_peg built": False,
        "dual_peg stepped": False,
        "dual_peg_robot built": False,
        "dual_peg_robot stepped": True,
    }


@pytest.mark.slow
def test_the_compiled_code_is_cached_where_numba_cache_dir_says(tmp_path: Path) -> None:
    """A fresh cache directory (as for a wheel in a read-only site-packages): the first
    compliant step compiles and writes numba's cache there; a second process loads it."""
    cache = tmp_path / "numba-cache"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    code = (
        "import time, numpy as np\n"
        "from mddpg.control import PForceController\n"
        "from mddpg.envs import BatchedPegInHole, load_task\n"
        "sim = BatchedPegInHole(load_task('dual_peg_robot'), PForceController(), 2, seed=0,"
        " mount_solver='compiled')\n"
        "sim.reset(); t0 = time.perf_counter(); sim.step(np.zeros((2, 6)))\n"
        "print(time.perf_counter() - t0)\n"
    )
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert first.returncode == 0, first.stderr
    index = sorted(p.name for p in cache.rglob("*.nbi"))
    assert any(name.startswith("_mount_jit.solve_batch-") for name in index), index
    second = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert second.returncode == 0, second.stderr
    assert float(second.stdout) < float(first.stdout)  # loaded, not compiled again

"""conf/train_sb3.yaml: its defaults follow mddpg-train's, and every mistake is one line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from mddpg.baselines.config import check_sb3_config, critic_widths
from mddpg.schema import ConfigError

from .conftest import composed


def test_composes_mddpg_trains_groups_and_agent_defaults() -> None:
    cfg = composed(
        ["task=triple_peg", "exp=authors_code", "agent.gamma=0.9", "agent.batch_size=32"]
    )
    sb3, tables = check_sb3_config(cfg)
    assert tables.task.n_pegs == 3 and tables.app.agent.critic_l2 == 1e-2  # the group, the exp
    assert (sb3.algo, sb3.gamma, sb3.batch_size) == ("td3", 0.9, 32)
    assert (sb3.learning_rate, sb3.tau, sb3.buffer_size) == (1e-3, 1e-3, 10000)
    assert sb3.actor_hidden == [64, 64]
    assert critic_widths(sb3, tables.app) == [128, 64]  # 64 state + 64 action branch, then 64
    sb3, tables = check_sb3_config(composed(["sb3.critic_hidden=[32,16]"]))
    assert critic_widths(sb3, tables.app) == [32, 16]


@pytest.mark.parametrize(
    ("override", "key", "found", "allowed"),
    [
        ("sb3.algo=td4", "sb3.algo", "the text 'td4'", "td3 | sac (did you mean 'td3'?)"),
        ("sb3.learning_rate=0", "sb3.learning_rate", "the number 0", "a number > 0"),
        ("sb3.actor_hidden=[64,0]", "sb3.actor_hidden[1]", "0", "a layer width >= 1"),
        ("sb3.td3.action_noise=-0.1", "sb3.td3.action_noise", "the number -0.1", ">= 0"),
        ("sb3.sac.ent_coef=auto_x", "sb3.sac.ent_coef", "the text 'auto_x'", "auto_<initial"),
        ("sb3.sac.ent_coef=-1", "sb3.sac.ent_coef", "the number -1", "a number > 0"),
        ("sb3.sac.target_entropy=high", "sb3.sac.target_entropy", "'high'", "auto, or a number"),
        ("sb3.buffer_size=8", "sb3.buffer_size", "found 8", "at least the 64 transitions"),
        ("resume=outputs/x", "resume", "'outputs/x'", "null (mddpg-train-sb3 runs are not"),
        ("seeds=4", "seeds", "found 4", "allowed: 1"),
        ("init_from=outputs/x", "init_from", "'outputs/x'", "null (SB3 runs start from"),
    ],
)
def test_a_mistake_names_the_key_what_was_found_and_what_is_allowed(
    override: str, key: str, found: str, allowed: str
) -> None:
    with pytest.raises(ConfigError) as err:
        check_sb3_config(composed([override]), {"app": "conf/train_sb3.yaml (test)"})
    text = str(err.value)
    assert text.startswith(f"conf/train_sb3.yaml (test): {key}: "), text
    assert found in text and allowed in text, text
    assert "\n" not in text


def test_the_tables_are_checked_as_mddpg_train_checks_them() -> None:
    with pytest.raises(ConfigError, match=r"mode: found the text 'residal'.*did you mean"):
        check_sb3_config(composed(["controller.mode=residal"]))


def run_app(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "mddpg.baselines.sb3", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=120,
    )


@pytest.mark.parametrize(
    ("override", "line"),
    [
        (
            "sb3.algo=ppo",
            "error: conf/train_sb3.yaml with overrides train.episodes=4 sb3.algo=ppo: sb3.algo: "
            "found the text 'ppo'; allowed: td3 | sac",
        ),
        (
            "sb3.lr=0.1",
            "error: conf/train_sb3.yaml: sb3.lr: unknown key; allowed: algo, actor_hidden, "
            "critic_hidden, "
            "learning_rate, batch_size, buffer_size, tau, gamma, td3, sac",
        ),
    ],
)
def test_the_command_gives_one_line_and_writes_nothing(
    override: str, line: str, tmp_path: Path
) -> None:
    result = run_app(["train.episodes=4", override], tmp_path)
    assert result.returncode == 1
    assert result.stderr.strip() == line
    assert result.stdout == ""
    assert not list(tmp_path.rglob("metrics.csv"))


def test_without_stable_baselines3_the_command_says_what_to_install(monkeypatch) -> None:
    from mddpg.baselines.sb3 import require_sb3

    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # import raises ImportError
    with pytest.raises(SystemExit, match=r'needs stable-baselines3: pip install "mddpg\[bench\]"'):
        require_sb3()

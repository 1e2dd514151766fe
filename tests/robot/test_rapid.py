"""The RAPID module cannot run here: these check that it is shipped and that its constants and
number formatting mirror the Python protocol (the module itself is untested on hardware)."""

from __future__ import annotations

import re
from fnmatch import fnmatch
from pathlib import Path

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from mddpg.robot import protocol as P
from mddpg.robot import rapid_module

ROOT = Path(__file__).resolve().parents[2]
MOD = Path(rapid_module())
TEXT = MOD.read_text()


def const(name: str) -> str:
    m = re.search(rf"CONST (?:num|string) {name} := (.+?);", TEXT)
    assert m, name
    return m[1].strip('"')


def test_the_module_is_package_data() -> None:
    assert MOD.is_file() and MOD.parent.parent == ROOT / "mddpg" / "robot"
    text = (ROOT / "pyproject.toml").read_text()
    section = text.split("[tool.setuptools.package-data]", 1)[1].split("\n[", 1)[0]
    m = re.search(r'^"mddpg\.robot" = \[([^\]]*)\]', section, re.MULTILINE)
    assert m, section
    patterns = [p.strip().strip('"') for p in m[1].split(",")]
    assert any(fnmatch("rapid/MddpgServer.mod", p) for p in patterns)


def test_constants_mirror_the_protocol() -> None:
    assert const("PROTO") == P.PROTOCOL
    assert int(const("VERSION")) == P.VERSION
    assert int(const("MAX_LINE")) == P.MAX_LINE
    assert (int(const("MM_DEC")), float(const("MM_LIM"))) == (P.MM.decimals, P.MM.limit)
    assert (int(const("DEG_DEC")), float(const("DEG_LIM"))) == (P.DEG.decimals, P.DEG.limit)
    assert (P.NEWTON.decimals, P.NEWTON.limit) == (P.MM.decimals, P.MM.limit)  # shared in RAPID
    assert (P.NM.decimals, P.NM.limit) == (P.DEG.decimals, P.DEG.limit)
    assert TEXT.count("MODULE MddpgServer") == 1 and TEXT.rstrip().endswith("ENDMODULE")


def test_the_module_answers_every_verb_with_known_codes() -> None:
    for verb in P.REQUEST_VERBS:
        assert f'verb = "{verb}"' in TEXT, verb
    codes = set(re.findall(r'Err seqs, "([A-Z]+)"', TEXT)) | set(
        re.findall(r'"ERR 0 ([A-Z]+) ', TEXT)
    )
    assert codes and codes <= set(P.ERROR_CODES), codes - set(P.ERROR_CODES)
    for reply in ("HELLO ", "PONG ", "POSE ", "FORCE ", "STOPPED ", "ERR "):
        assert f'"{reply}' in TEXT, reply


def test_the_modules_fixed_texts_fit_a_line() -> None:
    fixed = re.findall(r'Err seqs, "([A-Z]+)", "([^"]*)";', TEXT)
    assert len(fixed) >= 6
    # the one built text, with numbers at their widest (9 characters)
    fixed.append(("LIMIT", "beyond -9999.999 mm or -999.9999 deg per axis"))
    assert '"LIMIT", "beyond " + Fmt(MAX_MM' in TEXT and '" deg per axis";' in TEXT
    for code, text in fixed:
        line = P.encode_reply(P.ErrorReply(P.SEQ_MAX, code, text))  # shortened if too long
        assert P.FrameReader().feed(line)[0].fields[1:] == tuple(text.split(" ")), text
    for text in re.findall(r'SendLine "(ERR 0 [^"]*)"', TEXT):
        assert len(text) + 4 <= P.MAX_LINE


def rapid_fmt(v: float, dec: int, lim: float) -> str:
    """The module's Fmt, step by step, in the controller's 32-bit ``num``."""
    f = np.float32
    scale = f(10.0**dec)
    a = min(abs(f(v)), f(lim))
    n = f(np.round(a * scale))
    whole, frac = int(n) // int(scale), int(n) % int(scale)
    text = f"{whole}.{frac:0{dec}d}"
    return ("-" + text) if v < 0 and n > 0 else text


@given(
    st.sampled_from([P.MM, P.DEG]),
    st.integers(-9_999_999, 9_999_999),
    st.sampled_from([0.0, 0.3, -0.3]),
)
def test_the_modules_number_format_matches(fmt: P.NumFormat, k: int, offset: float) -> None:
    """On the values a robot reports (a grid of the last decimal, +-0.3 of a quantum) the
    RAPID formatting in 32-bit ``num`` writes the protocol's format, at most one unit of the
    last decimal off (the float32 value itself is that coarse beyond 1000 mm or 100 deg), and
    exactly the Python text below those magnitudes."""
    value = (k + offset) / 10**fmt.decimals
    text = rapid_fmt(value, fmt.decimals, fmt.limit)
    assert fmt.pattern.fullmatch(text), text
    quantum = 10.0**-fmt.decimals
    assert abs(float(text) - float(fmt.format(value))) <= quantum * 1.0001
    if abs(value) < (1000.0 if fmt is P.MM else 100.0):
        assert text == fmt.format(value)

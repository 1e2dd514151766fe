"""The line protocol without sockets: numbers, the 80-byte limit, framing under partial,
garbage, over-long and truncated input, requests and replies."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mddpg.robot import protocol as P
from mddpg.robot.errors import FrameError, ProtocolError

# ---------------------------------------------------------------------- numbers


def test_numbers_have_fixed_decimals_and_saturate() -> None:
    assert P.MM.format(1.23456) == "1.235"
    assert P.MM.format(2) == "2.000"
    assert P.DEG.format(-0.00004) == "0.0000"  # no "-0.0000"
    assert P.DEG.format(-0.00006) == "-0.0001"
    assert P.NEWTON.format(1e6) == "9999.999"  # a sensor at its range
    assert P.NEWTON.format(-1e6) == "-9999.999"
    assert P.NM.format(999.99996) == "999.9999"  # rounds up beyond the limit: saturated
    assert P.NEWTON.format(math.nan) == "nan"
    assert P.MM.parse("-12.345") == -12.345
    assert math.isnan(P.NEWTON.parse("nan", allow_nan=True))


@pytest.mark.parametrize("token", ["1.23", "1.2345", "12", "+1.000", "1e3", "nan", "", "12345.000"])
def test_numbers_parse_strictly(token: str) -> None:
    with pytest.raises(ValueError, match="allowed: a number with 3 decimals"):
        P.MM.parse(token)


def test_quantize_motion_refuses_what_cannot_be_sent() -> None:
    assert P.quantize_motion([0.00049, -0.0601, 1, 0.00004, 0.00006, -0.5]) == (
        0.0, -0.06, 1.0, 0.0, 0.0001, -0.5,
    )  # fmt: skip
    with pytest.raises(ValueError, match="found 5 numbers; allowed: 6"):
        P.quantize_motion([0.0] * 5)
    with pytest.raises(ValueError, match="found nan; allowed: a finite number of mm"):
        P.quantize_motion([math.nan, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"found 1000 deg; allowed: \|value\| <= 999.9999 deg"):
        P.quantize_motion([0, 0, 0, 0, 0, 1000])


# ---------------------------------------------------------------------- the 80-byte limit
EXTREME_POSE = (-9999.999,) * 3 + (-999.9999,) * 3
EXTREME_FM = (-9999.999,) * 3 + (-999.9999,) * 3


def every_message_at_its_longest() -> list[bytes]:
    s = P.SEQ_MAX
    out = [P.encode_request(P.Request(v, s)) for v in ("PING", "GET", "STOP", "HOME")]
    out += [
        P.encode_request(P.Request("HELLO", s, (P.PROTOCOL, P.VERSION))),
        P.encode_request(P.Request("MOVE", s, EXTREME_POSE)),
        P.encode_request(P.Request("RESET", s, ("robustness", P.MAX_SEED))),
        P.encode_reply(P.StateReply(s, EXTREME_POSE, EXTREME_FM)),
        P.encode_reply(P.StateReply(s, (-1e9,) * 6, (math.nan,) * 6)),  # saturated, nan
        P.encode_reply(P.HelloReply(s, "mddpg", 1, "virtual", 9999.999, 9999.999, 999.9999)),
        P.encode_reply(P.ErrorReply(s, "UNSUPPORTED", "x" * 200)),
        P.encode_reply(P.Pong(s)),
        P.encode_reply(P.Stopped(s)),
    ]
    return out


def test_every_line_fits_a_rapid_string() -> None:
    lines = [ln for msg in every_message_at_its_longest() for ln in msg.splitlines(keepends=True)]
    assert len(lines) == 15  # the two state replies are two lines each
    for line in lines:
        assert len(line) <= P.MAX_LINE == 80, line
        assert line.endswith(b"\n") and line.count(b"\n") == 1
    longest: dict[bytes, int] = {}
    for line in lines:
        verb = line.split(b" ")[0]
        longest[verb] = max(longest.get(verb, 0), len(line))
    assert longest[b"MOVE"] == longest[b"POSE"] == 74  # 6 numbers of 9 characters
    assert longest[b"FORCE"] == 75
    assert longest[b"ERR"] == 80  # a long text is shortened to fill the line exactly


def test_a_line_beyond_80_bytes_is_refused_on_both_sides() -> None:
    body_77 = "X" * 71  # "PING 1 " + 71 = 78 body characters, 82 bytes with "*HH\n"
    with pytest.raises(ProtocolError, match="allowed: 80 bytes"):
        P.encode_line("PING", 1, [body_77])
    ok = P.encode_line("PING", 1, ["X" * (P.MAX_BODY - len("PING 1 "))])
    assert len(ok) == 80
    reader = P.FrameReader()
    assert reader.feed(ok) == [P.Frame("PING", 1, ("X" * 69,))]
    too_long = ok[:-4] + b"X*" + P.checksum(ok[:-4] + b"X").encode() + b"\n"  # 81 bytes
    (bad,) = reader.feed(too_long)
    assert isinstance(bad, P.BadFrame) and bad.reason == "line of 81 bytes; allowed: 80"
    assert isinstance(P.parse_line(too_long[:-1]), P.BadFrame)


def test_error_text_is_cleaned_and_shortened_to_fit() -> None:
    line = P.encode_reply(P.ErrorReply(12, "LIMIT", "dz *beyond* ü " + "y" * 100))
    assert len(line) == 80
    (frame,) = P.FrameReader().feed(line)
    reply = P.ReplyAssembler().feed(frame)
    assert isinstance(reply, P.ErrorReply) and reply.code == "LIMIT"
    assert reply.text.startswith("dz ?beyond? ? yyy")


# ---------------------------------------------------------------------- framing
def sample_stream() -> tuple[bytes, list[P.Frame]]:
    msgs = every_message_at_its_longest()
    data = b"".join(msgs)
    return data, P.FrameReader().feed(data)


def test_byte_by_byte_equals_all_at_once() -> None:
    data, whole = sample_stream()
    assert all(isinstance(f, P.Frame) for f in whole) and len(whole) == 15
    reader = P.FrameReader()
    pieces = [item for i in range(len(data)) for item in reader.feed(data[i : i + 1])]
    assert pieces == whole
    assert reader.held == 0


def test_a_line_cut_anywhere_is_reported_and_the_next_line_is_read() -> None:
    good = P.encode_reply(P.StateReply(7, (1.0, 2.0, 3.0, 0.1, 0.2, 0.3), (4.0,) * 6))
    pose_line = good.split(b"\n")[0]
    for cut in range(len(pose_line)):  # every truncation, "\n" added by the sender
        items = P.FrameReader().feed(pose_line[:cut] + b"\n" + good)
        assert isinstance(items[0], P.BadFrame), cut
        assert items[1:] == P.FrameReader().feed(good), cut


def test_checksum_catches_a_changed_digit() -> None:
    line = P.encode_request(P.Request("MOVE", 3, (0.0, 0.0, -0.06, 0.0, 0.0, 0.0)))
    changed = line.replace(b"-0.060", b"-0.090")
    (bad,) = P.FrameReader().feed(changed)
    assert isinstance(bad, P.BadFrame) and bad.reason.startswith("checksum")


def test_overlong_garbage_is_dropped_once_with_bounded_memory() -> None:
    reader = P.FrameReader()
    for _ in range(100):  # 10 kB without a newline
        assert reader.feed(b"garbage!" * 12 + b"\x00\xff") == []
        assert reader.held < P.MAX_LINE
    assert reader.dropping
    good = P.encode_request(P.Request("PING", 5))
    items = reader.feed(b"tail\n" + good)
    assert len(items) == 2 and isinstance(items[0], P.BadFrame)
    assert items[0].reason == "line of 9805 bytes; allowed: 80"
    assert items[1] == P.Frame("PING", 5, ())
    assert not reader.dropping


@pytest.mark.parametrize(
    ("line", "reason"),
    [
        (b"", "empty line"),
        (b"PING 1*2", "no checksum"),
        (b"PING 1", "no checksum"),
        (b"PI\xffNG 1*00", "not printable ASCII"),
        (b"ping 1*" + P.checksum("ping 1").encode(), "no '<VERB> <seq>'"),
        (b"PING 01*" + P.checksum("PING 01").encode(), "no '<VERB> <seq>'"),
        (b"PING 100000*" + P.checksum("PING 100000").encode(), "no '<VERB> <seq>'"),
        (b"GET 1  x*" + P.checksum("GET 1  x").encode(), "empty field"),
    ],
)
def test_malformed_lines_say_why(line: bytes, reason: str) -> None:
    (bad,) = P.FrameReader().feed(line + b"\n")
    assert isinstance(bad, P.BadFrame) and reason in bad.reason


def test_crlf_and_lower_case_checksum_are_accepted() -> None:
    body = "STOPPED 42"
    line = f"{body}*{P.checksum(body).lower()}\r\n".encode()
    assert P.FrameReader().feed(line) == [P.Frame("STOPPED", 42, ())]


garbage = st.binary(min_size=0, max_size=120).map(lambda b: b.replace(b"\n", b"#"))


@settings(max_examples=150)
@given(
    st.lists(st.one_of(st.integers(0, 14), garbage), min_size=1, max_size=25),
    st.lists(st.integers(1, 40), min_size=1, max_size=50),
)
def test_fuzz_frames_survive_garbage_and_any_split(
    items: list[int | bytes], cuts: list[int]
) -> None:
    """Valid lines interleaved with garbage lines, fed in random pieces: every valid line
    comes out intact and in order, each garbage line as one BadFrame."""
    msgs = [ln for m in every_message_at_its_longest() for ln in m.splitlines(keepends=True)]
    stream, expected, n_garbage = b"", [], 0
    for item in items:
        if isinstance(item, int):
            stream += msgs[item]
            expected.append(P.parse_line(msgs[item][:-1]))
        else:
            stream += item + b"\n"
            n_garbage += 1
    reader, out, pos, i = P.FrameReader(), [], 0, 0
    while pos < len(stream):
        step = cuts[i % len(cuts)]
        out += reader.feed(stream[pos : pos + step])
        pos, i = pos + step, i + 1
    assert [x for x in out if isinstance(x, P.Frame)] == expected
    assert sum(isinstance(x, P.BadFrame) for x in out) == n_garbage
    assert reader.held == 0 and not reader.dropping


# ---------------------------------------------------------------------- messages
def test_replies_round_trip() -> None:
    replies = [
        P.HelloReply(1, "mddpg", 1, "virtual", 10.0, 1.0, 0.5),
        P.Pong(2),
        P.Stopped(3),
        P.StateReply(4, (1.5, -2.25, 160.125, 0.0123, -0.5, 0.0), (10.5, -3.25, 80.0, 0.5, 0, 1)),
        P.ErrorReply(5, "LIMIT", "dz -2 mm beyond 1 mm"),
    ]
    asm, reader = P.ReplyAssembler(), P.FrameReader()
    got = [r for f in reader.feed(b"".join(map(P.encode_reply, replies))) if (r := asm.feed(f))]
    assert got == replies


def test_assembler_reports_damaged_state_replies_with_their_seq() -> None:
    asm = P.ReplyAssembler()
    pose, force = P.FrameReader().feed(P.encode_reply(P.StateReply(9, (0.0,) * 6, (0.0,) * 6)))
    with pytest.raises(FrameError, match="FORCE 9 without its POSE") as exc:
        asm.feed(force)
    assert exc.value.seq == 9
    assert asm.feed(pose) is None
    (pong,) = P.FrameReader().feed(P.encode_reply(P.Pong(10)))
    with pytest.raises(FrameError, match="POSE 9 not followed by its FORCE") as exc:
        asm.feed(pong)
    assert exc.value.seq == 9 and exc.value.unread  # the PONG is still to be read
    assert asm.feed(pong) == P.Pong(10)  # the assembler is clean again
    with pytest.raises(FrameError, match="unknown reply verb 'WHAT'") as exc:
        asm.feed(P.Frame("WHAT", 11, ()))
    assert exc.value.seq == 11 and not exc.value.unread  # another request's: stale
    with pytest.raises(FrameError, match="POSE 12 has 5 numbers; allowed: 6"):
        asm.feed(P.Frame("POSE", 12, ("0.000",) * 5))


@pytest.mark.parametrize(
    ("frame", "code", "text"),
    [
        (P.Frame("JUMP", 4, ()), "SYNTAX", "unknown verb JUMP"),
        (P.Frame("MOVE", 4, ("0.000",) * 5), "SYNTAX", "MOVE takes 6 fields"),
        (P.Frame("MOVE", 4, ("0.06", *("0.000",) * 5)), "SYNTAX", "3 decimals"),
        (P.Frame("MOVE", 4, ("nan", *("0.000",) * 5)), "SYNTAX", "3 decimals"),
        (P.Frame("HELLO", 4, ("mddpg", "2")), "VERSION", "this robot speaks mddpg 1"),
        (P.Frame("HELLO", 4, ("other", "1")), "VERSION", "this robot speaks mddpg 1"),
        (P.Frame("RESET", 4, ("Random",)), "SYNTAX", "RESET takes <mode> [<seed>]"),
        (P.Frame("GET", 4, ("x",)), "SYNTAX", "GET takes 0 fields"),
    ],
)
def test_bad_requests_get_a_code(frame: P.Frame, code: str, text: str) -> None:
    with pytest.raises(P.BadRequest) as exc:
        P.decode_request(frame)
    assert (exc.value.seq, exc.value.code) == (4, code)
    assert text in exc.value.text


def test_requests_round_trip() -> None:
    reqs = [
        P.Request("HELLO", 1, ("mddpg", 1)),
        P.Request("MOVE", 2, (0.0, 0.0, -0.06, 0.001, 0.0, -0.0002)),
        P.Request("RESET", 3, ("search", 42)),
        P.Request("RESET", 4, ("random", None)),
        P.Request("STOP", 5),
    ]
    frames = P.FrameReader().feed(b"".join(map(P.encode_request, reqs)))
    assert [P.decode_request(f) for f in frames] == reqs


def test_sequence_numbers_wrap_and_skip_zero() -> None:
    assert P.next_seq(0) == 1 and P.next_seq(41) == 42
    assert P.next_seq(P.SEQ_MAX) == 1


@settings(max_examples=200)
@given(st.text(max_size=200), st.sampled_from(sorted(P.ERROR_CODES)), st.integers(0, P.SEQ_MAX))
def test_fuzz_any_error_text_makes_one_readable_line(text: str, code: str, seq: int) -> None:
    line = P.encode_reply(P.ErrorReply(seq, code, text))
    assert len(line) <= P.MAX_LINE
    (frame,) = P.FrameReader().feed(line)
    reply = P.ReplyAssembler().feed(frame)
    assert isinstance(reply, P.ErrorReply) and (reply.seq, reply.code) == (seq, code)


@pytest.mark.parametrize("fields", [["a", ""], ["a "], ["x*y"], ["é"]])
def test_encode_refuses_what_the_reader_would_refuse(fields: list[str]) -> None:
    with pytest.raises(ProtocolError, match="cannot encode"):
        P.encode_line("ERR", 1, fields)

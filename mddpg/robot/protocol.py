"""The PC <-> robot line protocol (version 1), without sockets: framing, numbers, messages.

Specification: ``docs/robot_protocol.md``. In short, every message is one ASCII line of at most
:data:`MAX_LINE` (80) bytes including its ``\\n`` (a RAPID ``string`` holds 80 characters)::

    <VERB> <seq> [<field> ...]*<HH>\\n

``seq`` is 1..99999 (0: "unknown", only in the robot's ``ERR 0 FRAME`` for a line it could not
read) and is echoed in every reply; ``HH`` is the XOR of the bytes before ``*`` as two hex
digits, so a line cut short, or with bytes changed, is detected. Numbers have fixed decimals
per quantity (:data:`MM`, :data:`DEG`, :data:`NEWTON`, :data:`NM`, :data:`SECONDS`) so each is
at most 9 characters; the 12 numbers of a state need two lines (``POSE`` then ``FORCE``).

Requests (PC -> robot) and their replies::

    HELLO <seq> mddpg <version>   -> HELLO <seq> mddpg <version> <kind> <watchdog s> <mm> <deg>
    PING <seq>                    -> PONG <seq>
    GET <seq>                     -> POSE <seq> x y z ox oy oz  +  FORCE <seq> fx fy fz mx my mz
    MOVE <seq> dx dy dz ax ay az  -> POSE + FORCE after the motion (relative, base frame)
    STOP <seq>                    -> STOPPED <seq>
    HOME <seq>                    -> POSE + FORCE at the home (approach) pose
    RESET <seq> <mode> [<seed>]   -> POSE + FORCE at a simulator start (virtual robot only)
    any                           -> ERR <seq> <code> <text>

:class:`FrameReader` turns received bytes into :class:`Frame` / :class:`BadFrame` items and
never desynchronises: a bad line is discarded up to the next ``\\n`` and reported once.
:class:`ReplyAssembler` joins ``POSE`` + ``FORCE`` into one :class:`StateReply`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

from mddpg.robot.errors import FrameError, ProtocolError

__all__ = [
    "DEG",
    "ERROR_CODES",
    "MAX_BODY",
    "MAX_LINE",
    "MM",
    "NEWTON",
    "NM",
    "PROTOCOL",
    "REQUEST_VERBS",
    "SECONDS",
    "SEQ_MAX",
    "STATE_VERBS",
    "VERSION",
    "BadFrame",
    "BadRequest",
    "ErrorReply",
    "Frame",
    "FrameReader",
    "HelloReply",
    "NumFormat",
    "Pong",
    "Reply",
    "ReplyAssembler",
    "Request",
    "StateReply",
    "Stopped",
    "checksum",
    "decode_request",
    "encode_line",
    "encode_reply",
    "encode_request",
    "next_seq",
    "parse_line",
    "quantize_motion",
]

PROTOCOL = "mddpg"
VERSION = 1
MAX_LINE = 80  # bytes per line, "\n" included: a RAPID string holds 80 characters
MAX_BODY = MAX_LINE - 4  # the body before "*HH\n"
SEQ_MAX = 99999  # sequence numbers run 1..SEQ_MAX, then wrap to 1; 0 = unknown
MAX_SEED = 2**32 - 1

REQUEST_VERBS = ("HELLO", "PING", "GET", "MOVE", "STOP", "HOME", "RESET")
STATE_VERBS = ("GET", "MOVE", "HOME", "RESET")  # requests answered with POSE + FORCE
MOTION_VERBS = ("MOVE", "HOME", "RESET")  # requests that move the robot (the long timeout)
IDEMPOTENT_VERBS = ("HELLO", "PING", "GET", "STOP")  # may be resent after a lost reply
ERROR_CODES = {
    "FRAME": "a line the robot could not read (checksum, too long, not ASCII); seq 0",
    "SYNTAX": "an unknown verb, a wrong number of fields or a malformed number",
    "HELLO": "a request before the handshake",
    "VERSION": "another protocol name or version",
    "LIMIT": "a MOVE beyond the robot's per-step limits",
    "MOTION": "the robot could not execute the motion (reach, joint limits, supervision)",
    "SENSOR": "the force sensor could not be read",
    "UNSUPPORTED": "a request this robot does not offer (RESET on a real robot)",
    "ARGUMENT": "a request whose arguments the robot refuses (e.g. an unknown RESET mode)",
    "INTERNAL": "anything else on the robot side",
}

_VERB = re.compile(r"[A-Z]{2,8}")
_SEQ = re.compile(r"0|[1-9][0-9]{0,4}")
_WORD = re.compile(r"[a-z][a-z0-9_]{0,15}")
_CODE = re.compile(r"[A-Z]{2,12}")


def next_seq(seq: int) -> int:
    """The sequence number after ``seq`` (1..SEQ_MAX, wrapping to 1)."""
    return 1 if seq >= SEQ_MAX else seq + 1


# ---------------------------------------------------------------------- numbers
@dataclass(frozen=True)
class NumFormat:
    """A fixed-decimal number of one quantity: ``decimals`` digits after the point,
    ``|value| <= limit``, ``unit`` for messages. At most 9 characters (sign included)."""

    decimals: int
    limit: float
    unit: str

    @property
    def pattern(self) -> re.Pattern[str]:
        whole = len(str(int(self.limit)))
        return re.compile(rf"-?[0-9]{{1,{whole}}}\.[0-9]{{{self.decimals}}}")

    def format(self, value: float, saturate: bool = True) -> str:
        """``value`` with exactly ``decimals`` decimals; ``nan`` for NaN. Beyond ``limit``:
        saturated (a sensor at its range) or, with ``saturate=False``, a ``ValueError``."""
        v = float(value)
        if math.isnan(v):
            if not saturate:
                raise ValueError(f"found nan; allowed: a finite number of {self.unit}")
            return "nan"
        r = round(v, self.decimals)
        if abs(r) > self.limit:
            if not saturate:
                raise ValueError(
                    f"found {v:g} {self.unit}; allowed: |value| <= "
                    f"{self.limit:.{self.decimals}f} {self.unit}"
                )
            r = math.copysign(self.limit, r)
        text = f"{r:.{self.decimals}f}"
        return text[1:] if text.startswith("-") and float(text) == 0.0 else text

    def parse(self, token: str, allow_nan: bool = False) -> float:
        """The number written by :meth:`format`; ``ValueError`` for anything else (a cut
        number has too few decimals)."""
        if token == "nan" and allow_nan:
            return math.nan
        if not self.pattern.fullmatch(token):
            raise ValueError(
                f"found '{token}'; allowed: a number with {self.decimals} decimals ({self.unit})"
            )
        return float(token)

    def quantize(self, value: float) -> float:
        """``value`` as it arrives on the other side (saturated, fixed decimals)."""
        return float(self.format(value))


MM = NumFormat(3, 9999.999, "mm")  # positions and translations
DEG = NumFormat(4, 999.9999, "deg")  # orientations and rotations
NEWTON = NumFormat(3, 9999.999, "N")  # forces
NM = NumFormat(4, 999.9999, "Nm")  # moments
SECONDS = NumFormat(3, 9999.999, "s")  # durations
POSE_FORMATS = (MM, MM, MM, DEG, DEG, DEG)
FM_FORMATS = (NEWTON, NEWTON, NEWTON, NM, NM, NM)


def quantize_motion(motion: Sequence[float]) -> tuple[float, ...]:
    """The 6 numbers of a MOVE ``[dx, dy, dz (mm), ax, ay, az (deg)]`` as the robot reads
    them. ``ValueError`` for a wrong length, NaN/inf or a value beyond the format."""
    values = [float(v) for v in motion]
    if len(values) != 6:
        raise ValueError(f"found {len(values)} numbers; allowed: 6 [dx, dy, dz, ax, ay, az]")
    return tuple(
        float(f.format(v, saturate=False)) for f, v in zip(POSE_FORMATS, values, strict=True)
    )


# ---------------------------------------------------------------------- frames
def checksum(body: bytes | str) -> str:
    """XOR of the bytes of ``body``, as two upper-case hex digits."""
    data = body.encode("ascii") if isinstance(body, str) else body
    x = 0
    for b in data:
        x ^= b
    return f"{x:02X}"


class Frame(NamedTuple):
    """One well-formed line: ``verb``, ``seq`` and the remaining space-separated fields."""

    verb: str
    seq: int
    fields: tuple[str, ...]


class BadFrame(NamedTuple):
    """A line that was discarded: why, and its first bytes (for messages)."""

    reason: str
    data: bytes


def encode_line(verb: str, seq: int, fields: Iterable[str] = ()) -> bytes:
    """One line ``<verb> <seq> <fields>*HH\\n``; :class:`ProtocolError` if it would exceed
    :data:`MAX_LINE` bytes or holds characters the protocol does not allow."""
    body = " ".join([verb, str(seq), *fields])
    if not _VERB.fullmatch(verb) or not (0 <= seq <= SEQ_MAX):
        raise ProtocolError(f"cannot encode verb '{verb}' with seq {seq}")
    if (
        not all(0x20 <= ord(c) <= 0x7E for c in body)
        or "*" in body
        or "  " in body
        or body.endswith(" ")
    ):
        raise ProtocolError(
            f"cannot encode '{body[:40]}': printable ASCII without '*', fields of one or "
            "more characters"
        )
    if len(body) > MAX_BODY:
        raise ProtocolError(
            f"line '{body[:40]}...' is {len(body) + 4} bytes; allowed: {MAX_LINE} bytes "
            "including '*HH\\n'"
        )
    return f"{body}*{checksum(body)}\n".encode("ascii")


def parse_line(line: bytes) -> Frame | BadFrame:
    """A line without its ``\\n`` (a trailing ``\\r`` is tolerated) as a :class:`Frame`, or a
    :class:`BadFrame` saying what is wrong."""
    shown = line[:32]
    if line.endswith(b"\r"):
        line = line[:-1]
    if len(line) + 1 > MAX_LINE:
        return BadFrame(f"line of {len(line) + 1} bytes; allowed: {MAX_LINE}", shown)
    if not line:
        return BadFrame("empty line", shown)
    if any(b < 0x20 or b > 0x7E for b in line):
        return BadFrame("bytes that are not printable ASCII", shown)
    text = line.decode("ascii")
    body, star, given = text.rpartition("*")
    if not star or len(given) != 2:
        return BadFrame("no checksum '*HH' at the end (a line cut short?)", shown)
    if given.upper() != checksum(body):
        return BadFrame(f"checksum {given}, the line gives {checksum(body)}", shown)
    parts = body.split(" ")
    if len(parts) < 2 or not _VERB.fullmatch(parts[0]) or not _SEQ.fullmatch(parts[1]):
        return BadFrame("no '<VERB> <seq>' at the start", shown)
    if any(not p for p in parts):
        return BadFrame("empty field (two spaces in a row)", shown)
    return Frame(parts[0], int(parts[1]), tuple(parts[2:]))


class FrameReader:
    """Bytes in, :class:`Frame` / :class:`BadFrame` out, for any split of the stream.

    At most :data:`MAX_LINE` bytes are buffered: a longer line is dropped while it streams in
    and reported once, as one :class:`BadFrame`, when its ``\\n`` arrives. Garbage without a
    newline merges with the next line, which is then reported bad: nothing after the next
    ``\\n`` is affected.
    """

    def __init__(self) -> None:
        self._buf = bytearray()
        self._dropped = 0  # bytes of an over-long line thrown away so far
        self._shown = b""  # its first bytes, for the report

    @property
    def held(self) -> int:
        """Bytes of an incomplete line held in memory (always below :data:`MAX_LINE`)."""
        return len(self._buf)

    @property
    def dropping(self) -> bool:
        """Whether an over-long line is being dropped (until its ``\\n``)."""
        return self._dropped > 0

    def reset(self) -> None:
        """Forget any partial line (a new connection)."""
        self._buf.clear()
        self._dropped = 0

    def feed(self, data: bytes) -> list[Frame | BadFrame]:
        out: list[Frame | BadFrame] = []
        start = 0
        while start < len(data):
            nl = data.find(b"\n", start)
            chunk = data[start:] if nl < 0 else data[start:nl]
            if self._dropped:
                self._dropped += len(chunk)
            else:
                self._buf += chunk
                if len(self._buf) >= MAX_LINE:  # no room left for the "\n": drop the line
                    self._dropped, self._shown = len(self._buf), bytes(self._buf[:32])
                    self._buf.clear()
            if nl < 0:
                break
            if self._dropped:
                out.append(
                    BadFrame(f"line of {self._dropped + 1} bytes; allowed: {MAX_LINE}", self._shown)
                )
                self._dropped = 0
            else:
                out.append(parse_line(bytes(self._buf)))
                self._buf.clear()
            start = nl + 1
        return out


# ---------------------------------------------------------------------- requests
@dataclass(frozen=True)
class Request:
    """A request. ``args`` by verb: HELLO ``(name, version)``, MOVE the motion (6 floats:
    mm, deg), RESET ``(mode, seed or None)``, the others ``()``."""

    verb: str
    seq: int
    args: tuple = ()


class BadRequest(Exception):
    """A request line the robot must refuse: it answers ``ERR <seq> <code> <text>``."""

    def __init__(self, seq: int, code: str, text: str) -> None:
        self.seq, self.code, self.text = seq, code, text
        super().__init__(f"{code}: {text}")


def encode_request(req: Request) -> bytes:
    """The line of ``req`` (MOVE numbers must fit their format: ``ValueError`` if not)."""
    v, a = req.verb, req.args
    if v == "HELLO":
        name, version = a or (PROTOCOL, VERSION)
        return encode_line(v, req.seq, (str(name), str(int(version))))
    if v == "MOVE":
        q = quantize_motion(a)
        return encode_line(v, req.seq, (f.format(x) for f, x in zip(POSE_FORMATS, q, strict=True)))
    if v == "RESET":
        mode, seed = a
        if not _WORD.fullmatch(str(mode)):
            raise ValueError(f"found mode '{mode}'; allowed: a lower-case word")
        fields = [str(mode)]
        if seed is not None:
            if not (0 <= int(seed) <= MAX_SEED):
                raise ValueError(f"found seed {seed}; allowed: 0..{MAX_SEED}")
            fields.append(str(int(seed)))
        return encode_line(v, req.seq, fields)
    if v in REQUEST_VERBS:
        return encode_line(v, req.seq)
    raise ProtocolError(f"unknown request verb '{v}'; allowed: {', '.join(REQUEST_VERBS)}")


def decode_request(frame: Frame) -> Request:
    """The robot side: a frame as a :class:`Request`, or :class:`BadRequest` with the code
    to answer (``SYNTAX``, ``VERSION``)."""
    v, seq, f = frame
    if v not in REQUEST_VERBS:
        raise BadRequest(seq, "SYNTAX", f"unknown verb {v}; allowed: {' '.join(REQUEST_VERBS)}")
    counts = {"HELLO": (2,), "MOVE": (6,), "RESET": (1, 2)}.get(v, (0,))
    if len(f) not in counts:
        raise BadRequest(seq, "SYNTAX", f"{v} takes {' or '.join(map(str, counts))} fields")
    if v == "HELLO":
        if f[0] != PROTOCOL or f[1] != str(VERSION):
            raise BadRequest(seq, "VERSION", f"this robot speaks {PROTOCOL} {VERSION}")
        return Request(v, seq, (f[0], VERSION))
    if v == "MOVE":
        try:
            motion = tuple(fmt.parse(t) for fmt, t in zip(POSE_FORMATS, f, strict=True))
        except ValueError as exc:
            raise BadRequest(seq, "SYNTAX", f"MOVE: {exc}") from None
        return Request(v, seq, motion)
    if v == "RESET":
        if not _WORD.fullmatch(f[0]) or (len(f) == 2 and not f[1].isdigit()):
            raise BadRequest(seq, "SYNTAX", "RESET takes <mode> [<seed>]")
        seed = int(f[1]) if len(f) == 2 else None
        if seed is not None and seed > MAX_SEED:
            raise BadRequest(seq, "SYNTAX", f"RESET seed beyond {MAX_SEED}")
        return Request(v, seq, (f[0], seed))
    return Request(v, seq)


# ---------------------------------------------------------------------- replies
@dataclass(frozen=True)
class HelloReply:
    """The handshake's answer: the robot's protocol, ``kind`` (``rapid`` or ``virtual``), its
    ``watchdog`` (s without a request before it stops and drops the connection) and per-MOVE
    limits ``max_translation`` (mm, each axis) and ``max_rotation`` (deg, each axis)."""

    seq: int
    name: str
    version: int
    kind: str
    watchdog: float
    max_translation: float
    max_rotation: float


@dataclass(frozen=True)
class Pong:
    seq: int


@dataclass(frozen=True)
class Stopped:
    seq: int


@dataclass(frozen=True)
class StateReply:
    """``pose`` ``[Px, Py, Pz (mm), Ox, Oy, Oz (deg)]`` and ``fm`` ``[Fx, Fy, Fz (N), Mx, My,
    Mz (Nm)]`` in the base frame (``nan`` allowed: a fault the link reports)."""

    seq: int
    pose: tuple[float, ...]
    fm: tuple[float, ...]


@dataclass(frozen=True)
class ErrorReply:
    seq: int
    code: str
    text: str


Reply = HelloReply | Pong | Stopped | StateReply | ErrorReply


def _clean_text(text: str, room: int) -> str:
    kept = "".join(c if 0x20 <= ord(c) <= 0x7E and c != "*" else "?" for c in str(text))
    return " ".join(kept.split())[:room].rstrip() or "-"


def encode_reply(reply: Reply) -> bytes:
    """The line(s) of ``reply``: two for a :class:`StateReply` (``POSE`` then ``FORCE``), one
    otherwise. An error's text is shortened to fit the line; state numbers saturate."""
    s = reply.seq
    if isinstance(reply, StateReply):
        pose = (f.format(x) for f, x in zip(POSE_FORMATS, reply.pose, strict=True))
        fm = (f.format(x) for f, x in zip(FM_FORMATS, reply.fm, strict=True))
        return encode_line("POSE", s, pose) + encode_line("FORCE", s, fm)
    if isinstance(reply, HelloReply):
        return encode_line(
            "HELLO",
            s,
            (
                reply.name,
                str(reply.version),
                reply.kind,
                SECONDS.format(reply.watchdog),
                MM.format(reply.max_translation),
                DEG.format(reply.max_rotation),
            ),
        )
    if isinstance(reply, Pong):
        return encode_line("PONG", s)
    if isinstance(reply, Stopped):
        return encode_line("STOPPED", s)
    if isinstance(reply, ErrorReply):
        head = f"ERR {s} {reply.code} "
        return encode_line("ERR", s, (reply.code, _clean_text(reply.text, MAX_BODY - len(head))))
    raise ProtocolError(f"cannot encode {type(reply).__name__}")


def _numbers(frame: Frame, formats: Sequence[NumFormat]) -> tuple[float, ...]:
    if len(frame.fields) != len(formats):
        raise FrameError(
            f"{frame.verb} {frame.seq} has {len(frame.fields)} numbers; allowed: {len(formats)}",
            frame.seq,
        )
    try:
        return tuple(f.parse(t, allow_nan=True) for f, t in zip(formats, frame.fields, strict=True))
    except ValueError as exc:
        raise FrameError(f"{frame.verb} {frame.seq}: {exc}", frame.seq) from None


class ReplyAssembler:
    """Frames in, replies out: joins ``POSE`` + ``FORCE`` of one seq into a
    :class:`StateReply`. :meth:`feed` returns a reply, or ``None`` while a ``POSE`` waits for
    its ``FORCE``; a damaged sequence (a ``FORCE`` without its ``POSE``, fields that do not
    parse, an unknown verb) raises :class:`FrameError` with ``seq`` set when known (so a line
    of another request is discarded as stale like any other). A ``POSE`` left without its
    ``FORCE`` raises with ``unread`` set on the error: the frame just fed was not consumed (feed
    it again: it may start the reply that is waited for)."""

    def __init__(self) -> None:
        self._pose: tuple[int, tuple[float, ...]] | None = None

    def reset(self) -> None:
        self._pose = None

    def feed(self, frame: Frame) -> Reply | None:
        pending, self._pose = self._pose, None
        v, s, f = frame
        if v == "FORCE":
            if pending is None or pending[0] != s:
                raise _frame_error(f"FORCE {s} without its POSE", s)
            return StateReply(s, pending[1], _numbers(frame, FM_FORMATS))
        if pending is not None:
            err = _frame_error(f"POSE {pending[0]} not followed by its FORCE", pending[0])
            err.unread = True
            raise err
        if v == "POSE":
            self._pose = (s, _numbers(frame, POSE_FORMATS))
            return None
        if v == "PONG" and not f:
            return Pong(s)
        if v == "STOPPED" and not f:
            return Stopped(s)
        if v == "ERR" and len(f) >= 2 and _CODE.fullmatch(f[0]):
            return ErrorReply(s, f[0], " ".join(f[1:]))
        if v == "HELLO" and len(f) == 6:
            try:
                hello = HelloReply(
                    s,
                    f[0],
                    int(f[1]),
                    f[2],
                    SECONDS.parse(f[3]),
                    MM.parse(f[4]),
                    DEG.parse(f[5]),
                )
            except ValueError as exc:
                raise _frame_error(f"HELLO {s}: {exc}", s) from None
            if hello.watchdog < 0 or hello.max_translation <= 0 or hello.max_rotation <= 0:
                raise _frame_error(
                    f"HELLO {s}: watchdog {hello.watchdog:g} s, limits "
                    f"{hello.max_translation:g} mm, {hello.max_rotation:g} deg; allowed: a "
                    "watchdog >= 0 (0: none) and limits > 0",
                    s,
                )
            return hello
        if v in ("PONG", "STOPPED", "ERR", "HELLO"):
            raise _frame_error(f"{v} {s} with fields {' '.join(f)!r}", s)
        raise _frame_error(f"unknown reply verb '{v}' (seq {s})", s)


def _frame_error(message: str, seq: int | None) -> FrameError:
    return FrameError(message, seq)

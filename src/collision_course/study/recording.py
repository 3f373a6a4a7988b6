"""Output files, written so that an interruption never leaves a broken one.

events.jsonl and trajectory.csv are streamed whole lines at a time and flushed every step, so
they stay parseable line by line at any moment; metrics.json is replaced atomically (write a
temporary file, fsync, rename), first with "complete": false, at the end with the totals.
"""
from __future__ import annotations

import json
import math
import os
import tempfile
from json.encoder import c_make_encoder, encode_basestring_ascii  # type: ignore[attr-defined]
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import UserError

if TYPE_CHECKING:
    from ..sim.simulation import Simulation, StepRecord

MARKER = ".collision-course"


def json_safe(obj: Any) -> Any:
    """NaN and inf never reach a file: they become null."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.generic):
        return json_safe(obj.item())
    return obj


_UMASK: list[int] = []


def file_mode() -> int:
    """The mode `open()` would give a new file: 0666 less the user's umask.

    mkstemp creates its file 0600 whatever the umask; an atomic write must not leave
    metrics.json private while trajectory.csv beside it is readable. The umask can only be
    read by setting it, so it is read once per process (before any worker thread exists).
    """
    if not _UMASK:
        mask = os.umask(0o022)
        os.umask(mask)
        _UMASK.append(mask)
    return 0o666 & ~_UMASK[0]


def write_atomic(path: str | Path, data: bytes | str) -> None:
    path = Path(path)
    raw = data.encode() if isinstance(data, str) else data
    mode = file_mode()
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        if hasattr(os, "fchmod"):
            os.fchmod(fd, mode)
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: str | Path, obj: Any) -> None:
    write_atomic(path, json.dumps(json_safe(obj), indent=2, allow_nan=False) + "\n")


def check_creatable(path: str | Path, flag: str) -> None:
    """Refuse a path whose nearest existing ancestor is not a folder (`afile.txt/x.gif`),
    naming the flag and the file in the way, before any work is done."""
    p = Path(path)
    for parent in p.parents:
        if parent.exists() or parent.is_symlink():
            if not parent.is_dir():
                raise UserError(f"{flag} {path}: {parent} is a file, not a folder")
            return


def prepare_out_dir(out: str | Path, force: bool = False) -> Path:
    """Create the output folder; refuse a non-empty one that is not ours unless forced."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a directory")
    check_creatable(out, "--out")
    if out.is_dir() and any(out.iterdir()) and not (out / MARKER).exists() and not force:
        raise UserError(f"--out {out}: directory is not empty and is not a collision-course output "
                        f"(use --force to write into it anyway)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"--out {out}: cannot create the folder: {exc.strerror or exc}") from None
    (out / MARKER).write_text("collision-course output folder\n")
    return out


_ENCODER = json.JSONEncoder(allow_nan=False, separators=(", ", ": "))
# The C encoder JSONEncoder.encode builds for every call, built once: events are never
# circular, so it needs no markers.
_C_ENCODE = (c_make_encoder(None, _ENCODER.default, encode_basestring_ascii, None, ": ", ", ", False, False, False)
             if c_make_encoder is not None else None)
_TEMPLATES: dict[tuple[str, ...], str] = {}    # per key sequence: '{"t": %s, "type": %s, ...}'
_STRINGS: dict[str, str] = {}                   # ids, types, names: JSON-quoted once


def _slow_line(ev: dict) -> str:
    try:
        return "".join(_C_ENCODE(ev, 0)) if _C_ENCODE is not None else _ENCODER.encode(ev)
    except (ValueError, TypeError):
        return _ENCODER.encode(json_safe(ev))


def event_line(ev: dict) -> str:
    """One event as JSON, the text json.dumps(json_safe(ev), separators=(", ", ": ")) gives.

    Events come in a handful of shapes whose values are strings (ids, types, names, which
    repeat), finite floats and None: those fill a template of the event's keys, with each
    string quoted once per run, in half the time of the C encoder. Anything else in a value
    (a list, NaN, inf, a numpy scalar, an int) is left to the encoder, and what it refuses to
    `json_safe`."""
    template = _template(tuple(ev))
    if not template:
        return _slow_line(ev)
    values = []
    for v in ev.values():
        kind = type(v)
        if kind is str:
            text = _STRINGS.get(v)
            if text is None:
                if len(_STRINGS) > 1_000_000:   # a long-lived process (a sweep worker): stay bounded
                    _STRINGS.clear()
                text = _STRINGS[v] = encode_basestring_ascii(v)
        elif kind is float and v - v == 0.0:     # finite
            text = float.__repr__(v)
        elif v is None:
            text = "null"
        else:
            return _slow_line(ev)
        values.append(text)
    return template % tuple(values)


def _template(keys: tuple) -> str:
    """'{"t": %s, "type": %s, ...}' for these keys ('' if a key is not a str: the encoder's)."""
    template = _TEMPLATES.get(keys)
    if template is None:
        template = _TEMPLATES.setdefault(
            keys, "{" + ", ".join(encode_basestring_ascii(k).replace("%", "%%") + ": %s" for k in keys) + "}"
            if all(type(k) is str for k in keys) else "")
    return template


def _quoted(col: tuple) -> list[str]:
    """JSON text of a column of strings, each quoted once per run (_STRINGS)."""
    try:
        return list(map(_STRINGS.__getitem__, col))
    except KeyError:
        if len(_STRINGS) > 1_000_000:
            _STRINGS.clear()
        for v in col:
            if v not in _STRINGS:
                _STRINGS[v] = encode_basestring_ascii(v)
        return list(map(_STRINGS.__getitem__, col))


def _column_text(col: tuple) -> list[str] | None:
    """A column of one key's values as event_line writes them, or None if some value needs
    the encoder (a list, an int, NaN, a numpy scalar...): then its events go one by one."""
    kinds = set(map(type, col))
    if kinds == {str}:
        return _quoted(col)
    if kinds == {float} and all(map(math.isfinite, col)):
        distinct = set(col)
        if len(distinct) * 2 < len(col) and 0.0 not in distinct:   # a step's times: one repr
            text = {v: float.__repr__(v) for v in distinct}       # (no zero: -0.0 == 0.0)
            return list(map(text.__getitem__, col))
        return list(map(float.__repr__, col))
    if kinds <= {float, type(None)} and all(v is None or v - v == 0.0 for v in col):
        return ["null" if v is None else float.__repr__(v) for v in col]
    return None


def event_lines(events: list[dict]) -> str:
    """Every event's `event_line` and a newline, the same text, made column by column.

    A step's events come in runs of one shape (the warnings, then the maneuvers, ...), so
    each run's values are converted a key at a time by C-level maps, and only the template
    fill stays per event; a run with a value only the encoder can write goes one by one."""
    out: list[str] = []
    n, k = len(events), 0
    shapes = [tuple(ev) for ev in events]
    while k < n:
        keys, end = shapes[k], k + 1
        while end < n and shapes[end] == keys:
            end += 1
        run = events[k:end]
        template = _template(keys)
        cols = [_column_text(col) for col in zip(*(tuple(ev.values()) for ev in run))] if template and keys else [None]
        if all(c is not None for c in cols):
            out.extend(map(template.__mod__, zip(*cols)))
        else:
            out.extend(map(event_line, run))
        k = end
    return "\n".join(out) + "\n" if out else ""


class EventLog:
    """Streams events.jsonl: one JSON object a line, flushed after every step."""

    def __init__(self, path: str | Path):
        self.fh = open(path, "w", encoding="utf-8", newline="\n")

    def on_step(self, sim: Simulation, record: StepRecord) -> None:
        if record.events:
            self.fh.write(event_lines(record.events))
            self.fh.flush()

    def on_finish(self, sim: Simulation, complete: bool) -> None:
        self.fh.close()


class TrajectoryLog:
    """Streams trajectory.csv: t, id, x, y, heading (deg), speed for every body at every step."""

    HEADER = "t,id,x,y,heading,speed\n"
    # From this many bodies a step's rows are formatted by one compiled pass
    # (_trajectory_kernel.py, the same bytes); fewer are quick in Python and need no numba.
    COMPILED_FROM = 256

    def __init__(self, path: str | Path, every: int = 1):
        self.fh = open(path, "wb")               # UTF-8 bytes, made once (no text layer)
        self.fh.write(self.HEADER.encode())
        self.every = max(1, every)
        self._ids: tuple[str, ...] | None = None
        self._id_bytes = np.empty(0, np.uint8)
        self._id_start = np.zeros(1, np.int64)
        self._buf = np.empty(0, np.uint8)

    def _rows(self, t: float, ids, pos, heading, speed) -> bytes:
        deg = (np.degrees(heading) + 180.0) % 360.0 - 180.0
        cols = np.column_stack((pos, deg, speed))
        ts = f"{t:.6f}"
        if len(cols) >= self.COMPILED_FROM:
            from ._trajectory_kernel import LIMIT
            if np.isfinite(cols).all() and float(np.abs(cols).max()) < LIMIT:
                return self._compiled_rows(ts, ids, cols)
        rows = cols.round(6).tolist()
        return "".join(f"{ts},{i},{r[0]!r},{r[1]!r},{r[2]!r},{r[3]!r}\n" for i, r in zip(ids, rows)).encode()

    def _compiled_rows(self, ts: str, ids, cols: np.ndarray) -> bytes:
        from ._trajectory_kernel import format_rows  # numba: imported on first use only
        if self._ids is None or tuple(ids) != self._ids:      # ids never change during a run
            self._ids = tuple(ids)
            encoded = [i.encode("utf-8") for i in self._ids]
            self._id_bytes = np.frombuffer(b"".join(encoded), np.uint8)
            self._id_start = np.concatenate(([0], np.cumsum([len(e) for e in encoded]))).astype(np.int64)
        t = np.frombuffer(ts.encode("ascii"), np.uint8)
        # per row: t, id, 4 values of at most 17 characters (sign, 8 + 6 digits, point), 5 separators
        size = len(cols) * (len(t) + 4 * 17 + 5) + len(self._id_bytes)
        if len(self._buf) < size:
            self._buf = np.empty(size, np.uint8)
        end = format_rows(t, self._id_bytes, self._id_start, np.ascontiguousarray(cols, dtype=float), self._buf)
        return self._buf[:end].tobytes()

    def on_step(self, sim: Simulation, record: StepRecord) -> None:
        if record.step % self.every:
            return
        speed = np.hypot(record.vel[:, 0], record.vel[:, 1])
        self.fh.write(self._rows(record.t, sim.table.ids, record.pos, record.heading, speed))
        self.fh.flush()

    def on_finish(self, sim: Simulation, complete: bool) -> None:
        st = sim.state()
        speed = np.hypot(st["vel"][:, 0], st["vel"][:, 1])
        self.fh.write(self._rows(sim.t, st["ids"], st["pos"], st["heading"], speed))
        self.fh.close()


class MetricsFile:
    """Keeps metrics.json valid at all times: incomplete at start, totals at the end."""

    def __init__(self, path: str | Path, collector):
        self.path = Path(path)
        self.collector = collector

    def start(self, sim: Simulation) -> None:
        write_json(self.path, self.collector.summary(sim))

    def on_step(self, sim: Simulation, record: StepRecord) -> None:
        pass

    def on_finish(self, sim: Simulation, complete: bool) -> None:
        write_json(self.path, self.collector.summary(sim))

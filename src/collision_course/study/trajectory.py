"""trajectory.csv or trajectory.parquet: the one place that knows how a trajectory is stored and read.

Both files hold the same columns, `t, id, x, y, heading, speed` (heading in degrees in
[-180, 180), speed in m/s), one row per body at every recorded step, bodies in the same order
in every block. CSV is the default because anything reads it; at 40-50 bytes a row it does not
scale (10,000 robots for an hour at 20 Hz would be about 37 GB). Parquet is for big runs:
positions, heading and speed as float32 (a tenth of a millimetre at 1 km, far below the
physics' own tolerance), `t` and `id` dictionary-encoded (one entry per step, one per body),
zstd, about 11 bytes a row, and read by pandas, polars and pyarrow a column at a time.

The parquet writer buffers rows and writes a row group every `FLUSH_SECONDS` of simulated
time: a run interrupted by SIGINT/SIGTERM closes the file through `on_finish` (the run's
`finish(False)`), which writes the buffered rows and the footer, so it is readable up to
the interrupt. Only a hard kill (SIGKILL, power loss) leaves a file without a footer.

`read_trajectory` is what `view OUTDIR`, `plot` and the Python API read either file with.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import UserError

COLUMNS = ("t", "id", "x", "y", "heading", "speed")
FORMATS = ("csv", "parquet")
FILES = {"csv": "trajectory.csv", "parquet": "trajectory.parquet"}
PIP_PARQUET = "pip install 'collision-course[parquet]'"
FLUSH_SECONDS = 5.0              # simulated seconds of rows in one row group
FLUSH_ROWS = 2_000_000           # and at most this many rows buffered (32 MB of float32 values)
METADATA_KEY = b"collision-course"


def require_pyarrow(what: str = "--trajectory-format parquet"):
    """pyarrow.parquet, or a one-line error with the command that installs it."""
    try:
        import pyarrow.parquet as pq
    except ImportError:
        raise UserError(f"{what} needs pyarrow, which is not installed: {PIP_PARQUET}") from None
    return pq


def check_format(fmt: str) -> str:
    if fmt not in FORMATS:
        raise UserError(f"--trajectory-format {fmt}: expected one of {', '.join(FORMATS)}")
    if fmt == "parquet":
        require_pyarrow()
    return fmt


def trajectory_path(folder: str | Path) -> Path | None:
    """The trajectory file of a run folder (parquet if both are there), or None."""
    folder = Path(folder)
    for fmt in ("parquet", "csv"):
        if (folder / FILES[fmt]).is_file():
            return folder / FILES[fmt]
    return None


def heading_degrees(heading: np.ndarray) -> np.ndarray:
    """Radians to the files' degrees in [-180, 180)."""
    return (np.degrees(heading) + 180.0) % 360.0 - 180.0


class ParquetTrajectoryLog:
    """Streams trajectory.parquet: the CSV's columns, a row group every FLUSH_SECONDS simulated."""

    def __init__(self, path: str | Path, every: int = 1, flush_seconds: float = FLUSH_SECONDS):
        self.pq = require_pyarrow()
        import pyarrow as pa

        self.pa = pa
        self.path = Path(path)
        self.every = max(1, every)
        self.flush_seconds = flush_seconds
        self.writer: Any = None                  # a pyarrow ParquetWriter from the first row group
        self._ids: list[str] | None = None
        self._dictionary = None
        self._indices = None                      # the id column's dictionary indices, reused
        self._times: list[float] = []             # per recorded step since the last row group:
        self._pos: list[np.ndarray] = []          # (N, 2) float32
        self._heading: list[np.ndarray] = []      # (N,) radians
        self._vel: list[np.ndarray] = []          # (N, 2)
        self._closed = False

    def _add(self, t: float, ids, pos: np.ndarray, heading: np.ndarray, vel: np.ndarray) -> None:
        """Keep a step's rows; converted to the file's units a whole row group at a time (at
        N = 1,000 numpy's per-call overhead, not the arithmetic, is what a step would pay)."""
        if self._ids is None:
            self._ids = list(ids)
            self._dictionary = self.pa.array(self._ids, self.pa.string())
        self._times.append(round(float(t), 6))    # the CSV's %.6f: both files give the same times
        self._pos.append(pos.astype(np.float32))
        self._heading.append(heading.copy())      # degrees from float64 radians, as the CSV
        self._vel.append(vel.copy())

    def _flush(self) -> None:
        if not self._times:
            return
        pa = self.pa
        n, steps = len(self._ids or ()), len(self._times)
        pos = np.stack(self._pos)                 # (steps, N, 2)
        vel = np.stack(self._vel)
        if self._indices is None or len(self._indices) != n * steps:
            self._indices = pa.array(np.tile(np.arange(n, dtype=np.int32), steps))
        ids = pa.DictionaryArray.from_arrays(self._indices, self._dictionary)
        values = (pos[..., 0], pos[..., 1], heading_degrees(np.stack(self._heading)).astype(np.float32),
                  np.hypot(vel[..., 0], vel[..., 1]).astype(np.float32))
        columns = [pa.array(np.repeat(np.array(self._times), n)), ids,
                   *(pa.array(np.ascontiguousarray(v).reshape(-1)) for v in values)]
        table = pa.Table.from_arrays(columns, names=list(COLUMNS))
        if self.writer is None:
            meta = {"bodies": n, "heading": "degrees", "columns": list(COLUMNS)}
            schema = table.schema.with_metadata({METADATA_KEY: json.dumps(meta).encode()})
            # Dictionaries for t (one value a step) and id (one a body); the float columns are
            # near-random in their low bits, where a dictionary only costs. x and y byte-stream
            # split: their sign and exponent bytes, alike across a crowd, compress apart from
            # the mantissa's (measured on the bench's dense world: 8.8 and 11.5 bytes a row at
            # N = 1,000 and 10,000 against 8.9 and 12.6 without). Statistics (min, max) for t
            # only, to select times by row group: on the floats they cost as much as zstd.
            self.writer = self.pq.ParquetWriter(
                self.path, schema, compression="zstd", use_dictionary=["t", "id"], write_statistics=["t"],
                column_encoding={"x": "BYTE_STREAM_SPLIT", "y": "BYTE_STREAM_SPLIT"})
        self.writer.write_table(table.replace_schema_metadata(self.writer.schema.metadata),
                                row_group_size=len(table))
        for kept in (self._times, self._pos, self._heading, self._vel):
            kept.clear()

    def on_step(self, sim, record) -> None:
        if record.step % self.every:
            return
        self._add(record.t, sim.table.ids, record.pos, record.heading, record.vel)
        rows = len(self._times) * len(record.pos)
        if record.t - self._times[0] + 1e-9 >= self.flush_seconds or rows >= FLUSH_ROWS:
            self._flush()

    def on_finish(self, sim, complete: bool) -> None:
        if self._closed:
            return
        self._closed = True
        st = sim.state()
        self._add(sim.t, st["ids"], st["pos"], st["heading"], st["vel"])
        self._flush()
        if self.writer is not None:
            self.writer.close()


@dataclass
class Trajectory:
    """A recorded trajectory as (T, N) arrays: `t` (T,), `ids` (N,), then x, y, heading
    (degrees, as in the file), speed, each (T, N) float64, row m being the m-th recorded time."""

    t: np.ndarray
    ids: list[str]
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    speed: np.ndarray

    @property
    def pos(self) -> np.ndarray:
        """(T, N, 2) positions."""
        return np.stack((self.x, self.y), axis=-1)


def read_trajectory(path: str | Path) -> Trajectory:
    """A run's trajectory from trajectory.csv or trajectory.parquet (or the run folder holding one).

    Rows come in blocks of one row per body at each recorded time, bodies in the same order;
    a run cut short may end in a partial block, which is dropped.
    """
    path = Path(path)
    if path.is_dir():
        found = trajectory_path(path)
        if found is None:
            raise UserError(f"{path}: no trajectory.csv or trajectory.parquet; expected the output "
                            f"folder of `collision-course run`")
        path = found
    if path.suffix == ".parquet":
        t, names, cols = _read_parquet(path)
    else:
        t, names, cols = _read_csv(path)
    if len(t) == 0:
        raise UserError(f"{path}: no rows")
    n = int(np.argmax(t != t[0])) or len(t)       # rows of the first recorded time
    steps = len(t) // n
    rows = steps * n
    names = np.asarray(names[:rows]).reshape(steps, n)
    if not (names == names[0]).all():
        raise UserError(f"{path}: rows are not blocks of the same {n} bodies in the same order")
    block = [c[:rows].reshape(steps, n).astype(float, copy=False) for c in cols]
    return Trajectory(t[:rows:n].astype(float), [str(s) for s in names[0]], *block)


def _read_csv(path: Path):
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=(0, 2, 3, 4, 5), ndmin=2)
        names = np.loadtxt(path, delimiter=",", skiprows=1, usecols=1, dtype=str, ndmin=1)
    except ValueError as exc:
        raise UserError(f"{path}: unreadable ({exc})") from None
    return data[:, 0], names, [data[:, c] for c in (1, 2, 3, 4)]


def _read_parquet(path: Path):
    pq = require_pyarrow(f"reading {path}")
    import pyarrow as pa

    try:
        table = pq.read_table(path, columns=list(COLUMNS))
    except (pa.ArrowException, OSError, KeyError) as exc:
        raise UserError(f"{path}: unreadable ({' '.join(str(exc).split())})") from None
    ids = table.column("id").combine_chunks()
    if pa.types.is_dictionary(ids.type):          # indices into the body names: compared as ints
        names = np.asarray(ids.dictionary.to_pylist(), dtype=object)[ids.indices.to_numpy(zero_copy_only=False)]
    else:
        names = np.asarray(ids.to_pylist(), dtype=object)
    cols = [table.column(c).to_numpy() for c in ("x", "y", "heading", "speed")]
    return table.column("t").to_numpy(), names, cols

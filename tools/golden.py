#!/usr/bin/env python3
"""Golden records of every shipped scenario: exact bytes where the machine matches, tolerances elsewhere.

    python tools/golden.py                      # run every shipped scenario, compare with the record
    python tools/golden.py --diff [NAME...]     # the first step, body, column and delta that differ
    python tools/golden.py --diff NAME --against DIR   # ... against another run's folder (or .gz files)
    python tools/golden.py --emulate-ulp ...    # the same, with numpy's transcendentals 1 ulp off
    python tools/golden.py --write              # store the records in tests/data/golden.json

A run is deterministic on one machine and one set of versions, so the record keeps the sha256
of events.jsonl and trajectory.csv together with the environment that wrote them (package
versions, architecture, C library, numpy's active SIMD features). On another CPU, numpy's
float64 sin/cos/arctan2/... take other code paths (AVX-512 machines use SVML, the rest the C
library's libm) that differ in the last bit, so the record also keeps what must hold anywhere:
the discrete events (type, pair or robot, action, substep index), bodies' positions at
checkpoint steps and at the end, the continuous event fields, and the metrics.
tests/test_golden.py holds every change of code to these records; a fix that changes results
rewrites them with --write in the commit that names it.
"""
from __future__ import annotations

import argparse
import contextlib
import csv
import gzip
import hashlib
import io
import json
import math
import platform
import sys
import tempfile
from collections.abc import Iterator
from importlib import metadata
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
STORE = ROOT / "tests" / "data" / "golden.json"
SCENARIOS = ROOT / "scenarios"
OUTPUTS = ("events.jsonl", "trajectory.csv")

# Versions whose code paths reach the numbers written (rendering and I/O packages do not).
NUMERIC_PACKAGES = ("numpy", "numba", "llvmlite", "pymunk", "scipy", "pyrvo")
CHECKPOINTS = 10          # positions kept at this many evenly spaced steps, plus the last row
# Fields of an event that are discrete (compared exactly); every other field but t is continuous.
DISCRETE_FIELDS = ("type", "a", "b", "robot", "action", "predictor", "wall")
# metrics.json keys that measure the host, not the run.
HOST_METRICS = ("wall_time_s",)
# A calm run's continuous values may differ by one unit in the last written place (values are
# written rounded to 6 decimals, and a last-bit difference can cross a rounding boundary):
# over 14 emulated other CPUs no calm scenario's written value, in any row of its trajectory,
# moved by more than 1e-6 (up to 197 of 5,136 rows of gen_circle_swap moved by that much),
# and the unrounded min_separation by at most 1e-14.
CALM_TOLERANCE = 1.5e-6
# Emulated other CPUs (direction, mantissa bit; see emulated_other_libm): ENSEMBLE decides
# which scenarios are calm and the bounds of the others when the record is written; HELD_OUT
# are other CPUs again, used only to check the record (tests/test_golden.py).
ENSEMBLE = tuple((direction, bit) for bit in range(6) for direction in (1.0, -1.0))
HELD_OUT = ((1.0, 6), (-1.0, 7))
# What a run that amplifies last bits until events move is held to: its outcomes, each within
# the range the ensemble gave, widened on both sides by WIDEN times the larger of that range
# and a floor (one for counts, none for the success flag, 5% of the value for the rest). One
# range was not enough: a held-out emulated CPU put circle_swap_50's extra_time_ratio_mean
# 1.04 ranges above the ensemble's largest (13 samples give a thin estimate of a chaotic
# outcome's spread).
AGGREGATES = ("contacts", "robot_robot_contacts", "robot_obstacle_contacts", "wall_contacts",
              "goals_reached", "arrived", "success", "warnings", "maneuvers", "deadlocks",
              "min_separation", "time_to_goal_mean", "time_to_goal_max", "extra_time_ratio_mean",
              "efficacy", "path_length_ratio_mean")
COUNTS = ("contacts", "robot_robot_contacts", "robot_obstacle_contacts", "wall_contacts",
          "goals_reached", "arrived", "warnings", "maneuvers", "deadlocks")
FLAGS = ("success",)
RELATIVE_FLOOR = 0.05
WIDEN = 2.0


# -- the environment a byte hash holds for ---------------------------------------------------

def simd_features() -> list[str]:
    """numpy's dispatched SIMD features that are active in this process, in numpy's order.

    This is what decides which float64 kernels numpy runs, so it follows NPY_DISABLE_CPU_FEATURES."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:                                       # numpy < 2
        from numpy.core._multiarray_umath import __cpu_dispatch__, __cpu_features__  # type: ignore[no-redef]
    return [name for name in __cpu_dispatch__ if __cpu_features__.get(name)]


def environment() -> dict[str, Any]:
    """What must be equal for two runs to give the same bytes (see the module docstring)."""
    versions = {}
    for name in NUMERIC_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    libc, libc_version = platform.libc_ver()
    return {"python": ".".join(platform.python_version_tuple()[:2]), "machine": platform.machine(),
            "libc": f"{libc} {libc_version}".strip(), "numpy_simd": simd_features() + EMULATING,
            "packages": versions}


def environment_mismatch(recorded: dict[str, Any], current: dict[str, Any] | None = None) -> str:
    """'' when `recorded` is this environment, else which entries differ (for a skip reason)."""
    current = environment() if current is None else current
    diffs = []
    for key in sorted(set(recorded) | set(current)):
        if key == "packages":
            for name in sorted(set(recorded.get(key, {})) | set(current.get(key, {}))):
                a, b = recorded.get(key, {}).get(name), current.get(key, {}).get(name)
                if a != b:
                    diffs.append(f"{name} {a} -> {b}")
        elif recorded.get(key) != current.get(key):
            diffs.append(f"{key} {recorded.get(key)} -> {current.get(key)}")
    return "; ".join(diffs)


# -- a run and what is kept of it ------------------------------------------------------------

def run(path: Path, out: Path) -> Path:
    """Run one scenario file to `out` as the CLI's `run` does (no rendering)."""
    from collision_course import load_scenario, run_to_folder

    run_to_folder(load_scenario(path), out, force=True)
    return out


def fingerprint(path: Path, out: Path) -> dict[str, str]:
    """Run one scenario file to `out` and hash its two deterministic outputs."""
    run(path, out)
    return hashes(out)


def hashes(out: Path) -> dict[str, str]:
    return {name: hashlib.sha256((out / name).read_bytes()).hexdigest() for name in OUTPUTS}


def _open_text(folder: Path, name: str) -> io.TextIOBase:
    """A run folder's file, or its gzipped copy (as in a shared folder of another machine's runs)."""
    for candidate in (folder / name, folder / f"{name}.gz"):
        if candidate.exists():
            if candidate.suffix == ".gz":
                return io.TextIOWrapper(gzip.open(candidate), encoding="utf-8")
            return candidate.open(encoding="utf-8")
    raise FileNotFoundError(f"{folder}: no {name} (nor {name}.gz)")


def read_events(folder: Path) -> list[dict[str, Any]]:
    with _open_text(folder, "events.jsonl") as fh:
        return [json.loads(line) for line in fh]


def read_trajectory(folder: Path) -> list[tuple[str, str, list[float]]]:
    """Rows (t as written, id, [x, y, heading, speed])."""
    with _open_text(folder, "trajectory.csv") as fh:
        reader = csv.reader(fh)
        next(reader)
        return [(r[0], r[1], [float(v) for v in r[2:]]) for r in reader]


def _ticks(folder: Path) -> float:
    """Substeps a second: an event's time times this is its substep index (exact integers)."""
    metrics = json.loads((folder / "metrics.json").read_text())
    import yaml
    dt = float(yaml.safe_load((folder / "scenario.yaml").read_text())["world"]["dt"])
    return metrics["substeps"] / dt


def event_key(ev: dict[str, Any], ticks: float) -> tuple:
    """What of an event must be equal on every machine: its substep index and discrete fields."""
    return (round(ev["t"] * ticks),) + tuple(ev.get(f) for f in DISCRETE_FIELDS)


def _numbers(d: dict[str, Any], prefix: str = "") -> dict[str, float]:
    """metrics.json flattened to the numbers that describe the run (None kept as NaN)."""
    flat: dict[str, float] = {}
    for key, value in d.items():
        name = prefix + key
        if isinstance(value, dict):
            flat.update(_numbers(value, name + "."))
        elif isinstance(value, bool):
            flat[name] = float(value)
        elif isinstance(value, (int, float)) and name not in HOST_METRICS:
            flat[name] = float(value)
        elif value is None:
            flat[name] = math.nan
    return flat


def summarise(folder: Path) -> dict[str, Any]:
    """The portable part of a run's record (see the module docstring)."""
    ticks = _ticks(folder)
    events = read_events(folder)
    rows = read_trajectory(folder)
    times = list(dict.fromkeys(t for t, _, _ in rows))
    picks = sorted({times[round(k * (len(times) - 1) / CHECKPOINTS)] for k in range(CHECKPOINTS + 1)})
    wanted = set(picks)
    checkpoints: dict[str, dict[str, list[float]]] = {}
    for t, ident, values in rows:
        if t in wanted:
            checkpoints.setdefault(t, {})[ident] = values[:2]
    continuous = [[v for k, v in ev.items() if k not in DISCRETE_FIELDS and k != "t"] for ev in events]
    return {"events": [list(event_key(ev, ticks)) for ev in events], "event_values": continuous,
            "checkpoints": checkpoints, "metrics": _numbers(json.loads((folder / "metrics.json").read_text()))}


def bounds(samples: list[dict[str, float]]) -> dict[str, list[float] | None]:
    """The range each AGGREGATE may take (None: it must be undefined, as in every sample)."""
    out: dict[str, list[float] | None] = {}
    for key in AGGREGATES:
        values = [m.get(key, math.nan) for m in samples]
        finite = [v for v in values if not math.isnan(v)]
        if not finite:
            out[key] = None
            continue
        lo, hi = min(finite), max(finite)
        floor = 1.0 if key in COUNTS else 0.0 if key in FLAGS else RELATIVE_FLOOR * max(abs(lo), abs(hi))
        width = hi - lo if key in FLAGS else WIDEN * max(hi - lo, floor)
        out[key] = [lo - width, hi + width]
    return out


def record(path: Path, out: Path) -> dict[str, Any]:
    """This machine's bytes and portable summary, and the scenario's class (see ENSEMBLE)."""
    run(path, out)
    portable = summarise(out)
    samples = [portable]
    for direction, bit in ENSEMBLE:
        with emulated_other_libm(direction, bit):
            samples.append(summarise(run(path, out.with_name(out.name + "-emulated"))))
    calm = all(not first_event_difference(portable["events"], s["events"]) for s in samples)
    portable["calm"] = calm
    if not calm:
        portable["bounds"] = bounds([s["metrics"] for s in samples])
    return {"sha256": hashes(out), "portable": portable}


def portable_differences(old: dict[str, Any], new: dict[str, Any], detail: bool = False) -> list[str]:
    """Why `new` (a summary) does not match the record `old`: [] when it does.

    A calm scenario keeps its discrete events exactly and its continuous values within
    CALM_TOLERANCE; one that amplifies last bits keeps its outcomes within the stored bounds."""
    if not old["calm"]:
        lines = []
        for key, allowed in old["bounds"].items():
            value = new["metrics"].get(key, math.nan)
            if allowed is None:
                if not math.isnan(value):
                    lines.append(f"{key} = {value}, undefined in every emulated run")
            elif math.isnan(value) or not allowed[0] <= value <= allowed[1]:
                lines.append(f"{key} = {value}, outside [{allowed[0]:.6g}, {allowed[1]:.6g}]")
        return lines
    lines = []
    ev = first_event_difference(old["events"], new["events"])
    if ev:
        lines.append(ev)
    drift, where = position_drift(old["checkpoints"], new["checkpoints"])
    if drift > CALM_TOLERANCE or (detail and drift):
        lines.append(first_checkpoint_difference(old["checkpoints"], new["checkpoints"]) if detail
                     else f"checkpoint positions differ by up to {drift:.3g} m ({where})")
    vd, vwhere = value_drift(old["event_values"], new["event_values"])
    if vd > CALM_TOLERANCE or (detail and vd):
        lines.append(f"event values differ by up to {vd:.3g} ({vwhere})")
    lines += [f"metric {m}" for m in metric_differences(old["metrics"], new["metrics"], 1e-9,
                                                          0.0 if detail else CALM_TOLERANCE)]
    return lines


# -- comparing ---------------------------------------------------------------------------------

def _flat(values: list[Any]) -> list[float]:
    out: list[float] = []
    for v in values:
        out.extend(_flat(v) if isinstance(v, list) else [float(v)] if isinstance(v, (int, float)) else [])
    return out


def first_event_difference(a: list[list[Any]], b: list[list[Any]]) -> str:
    """'' when the discrete event sequences agree, else the first event that differs."""
    for k, (x, y) in enumerate(zip(a, b)):
        if list(x) != list(y):
            return f"event {k}: {x} != {y}"
    if len(a) != len(b):
        longer = a if len(a) > len(b) else b
        return f"{len(a)} events != {len(b)}; first extra: {longer[min(len(a), len(b))]}"
    return ""


def position_drift(a: dict[str, dict[str, list[float]]], b: dict[str, dict[str, list[float]]]) -> tuple[float, str]:
    """Largest position difference over the checkpoints both have, and where it is."""
    worst, where = 0.0, ""
    for t in a:
        for ident, xy in a[t].items():
            other = b.get(t, {}).get(ident)
            if other is None:
                return math.inf, f"t={t} {ident}: missing"
            d = max(abs(p - q) for p, q in zip(xy, other))
            if d > worst:
                worst, where = d, f"t={t} {ident}"
    return worst, where


def first_checkpoint_difference(a: dict[str, dict[str, list[float]]], b: dict[str, dict[str, list[float]]]) -> str:
    """The earliest checkpoint step at which a body's position differs: step time, body, column, delta."""
    for t in sorted(a, key=float):
        for ident, xy in a[t].items():
            other = b.get(t, {}).get(ident)
            if other is None:
                return f"checkpoint t={t}: body {ident} missing"
            for column, p, q in zip(("x", "y"), xy, other):
                if p != q:
                    return f"checkpoint t={t}, body {ident}, column {column}: {p!r} -> {q!r} (delta {q - p:+.3g})"
    return ""


def value_drift(a: list[list[Any]], b: list[list[Any]]) -> tuple[float, str]:
    worst, where = 0.0, ""
    for k, (x, y) in enumerate(zip(a, b)):
        for p, q in zip(_flat(x), _flat(y)):
            if abs(p - q) > worst:
                worst, where = abs(p - q), f"event {k}"
    return worst, where


def metric_differences(a: dict[str, float], b: dict[str, float], rel: float, abs_: float,
                       keys: list[str] | None = None) -> list[str]:
    """Metrics that differ by more than abs_ + rel * |value| (NaN equals NaN)."""
    out = []
    for key in keys if keys is not None else sorted(set(a) | set(b)):
        x, y = a.get(key, math.nan), b.get(key, math.nan)
        if math.isnan(x) and math.isnan(y):
            continue
        if math.isnan(x) or math.isnan(y) or abs(x - y) > abs_ + rel * abs(x):
            out.append(f"{key}: {x} -> {y}")
    return out


def first_row_difference(a: Path, b: Path) -> str:
    """The first trajectory row of two runs that differs: step time, body, column and delta."""
    columns = ("x", "y", "heading", "speed")
    rows_a, rows_b = read_trajectory(a), read_trajectory(b)
    for (ta, ia, va), (tb, ib, vb) in zip(rows_a, rows_b):
        if (ta, ia) != (tb, ib):
            return f"rows out of step: t={ta} {ia} against t={tb} {ib}"
        for name, x, y in zip(columns, va, vb):
            if x != y:
                return f"trajectory: first difference at t={ta}, body {ia}, column {name}: {x!r} -> {y!r} (delta {y - x:+.3g})"
    if len(rows_a) != len(rows_b):
        return f"trajectory: {len(rows_a)} rows against {len(rows_b)}"
    return ""


def first_event_line_difference(a: Path, b: Path) -> str:
    ea, eb = read_events(a), read_events(b)
    for k, (x, y) in enumerate(zip(ea, eb)):
        if x != y:
            keys = sorted(set(x) | set(y), key=lambda f: (f != "t", f != "type", f))
            delta = [f"{f}: {x.get(f)!r} -> {y.get(f)!r}" for f in keys if x.get(f) != y.get(f)]
            return f"events: first difference at line {k + 1} (t={x.get('t')}, {x.get('type')}): " + ", ".join(delta)
    if len(ea) != len(eb):
        return f"events: {len(ea)} lines against {len(eb)}"
    return ""


# -- emulating another CPU's last bits -----------------------------------------------------------

# numpy's float64 functions that are not correctly rounded, and so differ between SVML (AVX-512)
# and the C library; sqrt, +, *, / are IEEE exact everywhere. (hypot has no SIMD loop: it is the
# C library's on every CPU, and compiled kernels call it.)
TRANSCENDENTALS = ("sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh",
                   "tanh", "exp", "exp2", "expm1", "log", "log2", "log10", "log1p", "cbrt", "power")


EMULATING: list[str] = []     # the perturbation in force, reported by environment()


def _nudged(ufunc: Any, direction: float, bit: int) -> Any:
    import numpy as np

    def call(*args: Any, **kwargs: Any) -> Any:
        result = ufunc(*args, **kwargs)
        arr = np.asarray(result)
        if arr.dtype != np.float64:
            return result
        # one ulp on the results whose last mantissa bit is set: about half of them, as two
        # implementations that round differently disagree on some results and not on others
        odd = ((arr.view(np.uint64) >> np.uint64(bit)) & np.uint64(1)).astype(bool) & np.isfinite(arr)
        moved = np.where(odd, np.nextafter(arr, direction * np.inf), arr)
        if isinstance(result, np.ndarray):
            result[...] = moved
            return result
        return type(result)(moved[()]) if np.isscalar(result) else moved
    call.__wrapped__ = ufunc  # type: ignore[attr-defined]
    return call


@contextlib.contextmanager
def emulated_other_libm(direction: float = 1.0, bit: int = 0) -> Iterator[None]:
    """numpy's transcendental functions, as the package calls them (`np.sin(...)`), one ulp off
    (towards `direction`) on the half of their results whose mantissa bit `bit` is set: a
    stand-in for a CPU whose math library rounds otherwise. Each (direction, bit) is another
    such CPU.

    Compiled kernels call their own libm and Python's math module is untouched, as on a real
    AVX-512 machine, where only numpy's own SIMD loops change."""
    import numpy as np
    with contextlib.suppress(ImportError):
        import numba.np.npyimpl  # noqa: F401  (numba reads numpy's ufuncs once, when this loads)

    saved = {name: getattr(np, name) for name in TRANSCENDENTALS}
    try:
        for name, ufunc in saved.items():
            setattr(np, name, _nudged(ufunc, direction, bit))
        EMULATING.append(f"emulated libm: 1 ulp {'up' if direction > 0 else 'down'} on mantissa bit {bit}")
        yield
    finally:
        EMULATING.clear()
        for name, ufunc in saved.items():
            setattr(np, name, ufunc)


# -- the command --------------------------------------------------------------------------------

def load_store() -> dict[str, Any]:
    return json.loads(STORE.read_text())


def _report(name: str, stored: dict[str, Any], out: Path, same_env: bool, detail: bool) -> list[str]:
    """What differs from the record (with `detail`, every difference, however small)."""
    lines = []
    if same_env and hashes(out) != stored["sha256"]:
        lines.append("bytes differ in the recorded environment")
    lines += portable_differences(stored["portable"], summarise(out), detail)
    return [f"{name}: {line}" for line in lines]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="\n".join(__doc__.splitlines()[2:8]))
    parser.add_argument("names", nargs="*", help="shipped scenario names (default: all)")
    parser.add_argument("--write", action="store_true", help=f"store the records in {STORE.relative_to(ROOT)}")
    parser.add_argument("--diff", action="store_true",
                        help="name the first difference from the record (or from --against), not hashes")
    parser.add_argument("--against", type=Path, help="with --diff and one NAME: another run's folder to compare with")
    parser.add_argument("--emulate-ulp", action="store_true",
                        help="run with numpy's transcendental functions one ulp off (another CPU's libm)")
    args = parser.parse_args(argv)
    names = args.names or sorted(p.stem for p in SCENARIOS.glob("*.yaml"))
    unknown = [n for n in names if not (SCENARIOS / f"{n}.yaml").exists()]
    if unknown:
        parser.error(f"no shipped scenario {', '.join(unknown)}")
    if args.against and len(names) != 1:
        parser.error("--against compares one scenario: name it")
    if args.write and (args.emulate_ulp or args.against):
        parser.error("--write stores this machine's own runs: drop --emulate-ulp / --against")
    env = environment()
    # a partial --write (names given) updates those records only, and only where the others
    # were written on this environment: one store holds one environment's bytes
    kept: dict[str, Any] = {}
    if args.write and args.names and STORE.exists():
        old = load_store()
        if environment_mismatch(old.get("environment", {}), env):
            parser.error(f"the stored records come from another environment "
                         f"({environment_mismatch(old['environment'], env)}): rewrite them all (--write, no names)")
        kept = {k: v for k, v in old.get("scenarios", {}).items() if k not in names}
    store = {} if args.write or not STORE.exists() else load_store()
    same_env = not environment_mismatch(store.get("environment", {}), env) if store else False
    if store and not same_env:
        print(f"environment differs from the record ({environment_mismatch(store['environment'], env)}): "
              "bytes are not compared, only the portable record")
    records: dict[str, Any] = {}
    problems = 0
    with tempfile.TemporaryDirectory() as tmp, (emulated_other_libm() if args.emulate_ulp else contextlib.nullcontext()):
        for name in names:
            out = Path(tmp) / name
            if not args.write:
                run(SCENARIOS / f"{name}.yaml", out)
            if args.write:
                records[name] = record(SCENARIOS / f"{name}.yaml", out)
                print(name, records[name]["sha256"]["events.jsonl"][:12], records[name]["sha256"]["trajectory.csv"][:12])
                continue
            if args.against:
                lines = [line for line in (first_event_line_difference(args.against, out),
                                           first_row_difference(args.against, out)) if line]
                lines = [f"{name}: {line}" for line in lines]
            elif name not in store.get("scenarios", {}):
                lines = [f"{name}: no record (run tools/golden.py --write)"]
            else:
                lines = _report(name, store["scenarios"][name], out, same_env, args.diff)
            problems += bool(lines)
            print("\n".join(lines) if lines else f"{name}: same")
    if args.write:
        STORE.parent.mkdir(parents=True, exist_ok=True)
        tmp_store = STORE.with_suffix(".tmp")
        tmp_store.write_text(json.dumps({"environment": env, "scenarios": {**kept, **records}}, sort_keys=True,
                                        separators=(",", ":")) + "\n")
        tmp_store.replace(STORE)
        print(f"wrote {STORE}")
        return 0
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())

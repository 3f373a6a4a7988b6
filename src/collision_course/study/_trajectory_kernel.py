"""Compiled formatting of trajectory.csv rows: the same bytes as Python's repr of the rounded values.

Why: a row is four floats, and Python's float repr (shortest round-trip digits) is slow
enough per number that a large crowd's recording would cost more than its prediction
(docs/performance.md has the measurements).
The values written are numpy's `round(6)` of each number, that is d = rint(x * 1e6) / 1e6,
the double nearest to the 6-decimal number q = rint(x * 1e6) / 10^6. For |q| below 1e8 no
other decimal of 6 or fewer places lies within half a unit in the last place of d, so repr(d)
is q's own digits: fixed point with trailing zeros removed (at least one decimal), or, below
1e-4, Python's exponent form (`5e-06`, `1.2e-05`), and `-0.0` for a negative zero. The caller
checks the range (finite, below 1e8) and keeps the Python path for anything else; the two
are compared byte for byte in tests/test_trajectory_kernel.py.

reference: the Python repr path of study/trajectory.py (tests/test_trajectory_kernel.py).
"""
from __future__ import annotations

import numpy as np
from numba import njit

LIMIT = 1e8   # |value| below this: the digits above are exactly repr's

_ZERO, _DOT, _MINUS, _COMMA, _NL = 48, 46, 45, 44, 10


@njit(cache=True)
def _put_digits(out: np.ndarray, p: int, v: int, width: int) -> int:
    """v >= 0 in decimal, left-padded with zeros to `width` digits (width 0: as many as needed)."""
    n, w = 0, v
    while w > 0:
        w //= 10
        n += 1
    n = max(n, width, 1)
    for k in range(n - 1, -1, -1):
        out[p + k] = _ZERO + v % 10
        v //= 10
    return p + n


@njit(cache=True)
def _put_exponent(out: np.ndarray, p: int, e: int) -> int:
    out[p], out[p + 1], out[p + 2], out[p + 3] = 101, _MINUS, _ZERO, _ZERO + e   # e-0e
    return p + 4


@njit(cache=True)
def _put_value(out: np.ndarray, p: int, x: float) -> int:
    """repr(float(np.round(x, 6))) as ASCII at out[p:], returning the end."""
    q = np.rint(x * 1e6)
    if np.signbit(q):
        out[p] = _MINUS
        p += 1
    a = np.int64(abs(q))
    if a == 0:
        out[p], out[p + 1], out[p + 2] = _ZERO, _DOT, _ZERO
        return p + 3
    if a < 10:                                   # d e-06
        out[p] = _ZERO + a
        return _put_exponent(out, p + 1, 6)
    if a < 100:                                  # d[.d] e-05
        out[p] = _ZERO + a // 10
        p += 1
        if a % 10:
            out[p], out[p + 1] = _DOT, _ZERO + a % 10
            p += 2
        return _put_exponent(out, p, 5)
    p = _put_digits(out, p, a // 1000000, 0)
    out[p] = _DOT
    p += 1
    frac, width = a % 1000000, 6
    if frac == 0:
        out[p] = _ZERO
        return p + 1
    while frac % 10 == 0:
        frac //= 10
        width -= 1
    return _put_digits(out, p, frac, width)


@njit(cache=True)
def format_rows(t: np.ndarray, ids: np.ndarray, id_start: np.ndarray, cols: np.ndarray, out: np.ndarray) -> int:
    """Rows `t,id,c0,c1,c2,c3\\n` (t and ids as given, ASCII/UTF-8 bytes) into out; the length."""
    p = 0
    for r in range(cols.shape[0]):
        for k in range(len(t)):
            out[p + k] = t[k]
        p += len(t)
        out[p] = _COMMA
        p += 1
        for k in range(id_start[r], id_start[r + 1]):
            out[p] = ids[k]
            p += 1
        for c in range(cols.shape[1]):
            out[p] = _COMMA
            p = _put_value(out, p + 1, cols[r, c])
        out[p] = _NL
        p += 1
    return p

"""The shared sort kernels (sim/_sort_kernel.py) against numpy's stable argsort."""
from __future__ import annotations

import numpy as np
import pytest

from collision_course.sim._sort_kernel import group, insert_sorted, sort_by_key, sort_values


@pytest.mark.parametrize("seed", range(5))
def test_group_is_a_stable_counting_sort(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 20))
    owner = rng.integers(0, n, int(rng.integers(0, 60)))
    start, rows = group(owner, n)
    assert np.array_equal(rows, np.argsort(owner, kind="stable"))
    assert np.array_equal(start, np.concatenate(([0], np.cumsum(np.bincount(owner, minlength=n)))))


@pytest.mark.parametrize("seed", range(5))
def test_sort_values_sorts_only_its_range(seed):
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 10, 30)
    want = a.copy()
    want[5:25] = np.sort(a[5:25])
    sort_values(a, 5, 25)
    assert np.array_equal(a, want)


@pytest.mark.parametrize("descending", [False, True])
@pytest.mark.parametrize("seed", range(5))
def test_sort_by_key_is_stable(seed, descending):
    rng = np.random.default_rng(seed)
    key = rng.integers(0, 5, 25).astype(np.float64)     # many ties
    order = rng.permutation(25)
    count = 20
    want = order.copy()
    sign = -1.0 if descending else 1.0
    want[:count] = order[:count][np.argsort(sign * key[order[:count]], kind="stable")]
    sort_by_key(order, count, key, descending)
    assert np.array_equal(order, want)


@pytest.mark.parametrize("seed", range(5))
def test_insert_sorted_keeps_the_nearest_in_arrival_order(seed):
    rng = np.random.default_rng(seed)
    keys = rng.integers(0, 6, 40).astype(np.float64)
    cap = 7
    key, item, m = np.empty(cap), np.empty(cap, np.int64), 0
    for i, k in enumerate(keys):
        if m == cap and not k < key[cap - 1]:
            continue
        m = insert_sorted(key, item, m, k, i)
    want = np.argsort(keys, kind="stable")[:cap]
    assert m == cap and np.array_equal(item, want) and np.array_equal(key, keys[want])

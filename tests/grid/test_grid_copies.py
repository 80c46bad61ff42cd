"""Grid.with_fault_array: a grid derived from a valid one with other fault nodes, the rest of
its fields shared; the new faults are checked and frozen like the constructor's."""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
import pytest

from prfplan.errors import InputError
from prfplan.grid import Grid


def _grid() -> Grid:
    rng = np.random.default_rng(3)
    occ = rng.random((5, 7)) < 0.3
    return Grid(6, 4, 0.25, (1.0, -2.0), occ, rng.random((5, 6)) < 0.2,
                rng.random((4, 7)) < 0.2, occ, 0.1)


def test_with_fault_array_equals_dataclass_replace():
    grid = _grid()
    fault = np.ones(grid.shape, bool)
    fault[1:3, 2:5] = False
    fault.setflags(write=False)
    fast, slow = grid.with_fault_array(fault), replace(grid, fault=fault)
    assert fast is not grid and type(fast) is Grid
    assert fast.fault is fault  # frozen, C-contiguous bool: kept without a copy
    for f in fields(Grid):
        a, b = getattr(fast, f.name), getattr(slow, f.name)
        if isinstance(a, np.ndarray):
            assert np.array_equal(a, b) and a.dtype == b.dtype
        else:
            assert a == b
    assert np.array_equal(grid.fault, _grid().fault)  # the source grid is unchanged


def test_with_fault_array_copies_and_freezes_a_writable_array():
    grid = _grid()
    fault = np.zeros(grid.shape, np.uint8)
    derived = grid.with_fault_array(fault)
    fault[0, 0] = 1
    assert derived.fault.dtype == np.bool_ and not derived.fault[0, 0]
    assert not derived.fault.flags.writeable
    with pytest.raises(AttributeError):
        derived.m = 3  # still a frozen dataclass


def test_with_fault_array_rejects_a_wrong_shape():
    with pytest.raises(InputError, match="fault: expected shape"):
        _grid().with_fault_array(np.zeros((4, 7), bool))

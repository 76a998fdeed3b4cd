"""orbit_conditions' vector lengths are numpy's own, bit for bit (the insertion conditions
of every report and of the optimiser's constraints are read from them)."""

from __future__ import annotations

import math

import numpy as np

from launchtool.simulation.orbit import _norm


def test_the_length_is_numpys_norm_bit_for_bit() -> None:
    rng = np.random.default_rng(5)
    vectors = [rng.normal(0.0, 10.0 ** rng.uniform(-3, 8), 3) for _ in range(2000)]
    vectors += [np.array([6.5e6, 0.0, 0.0]), np.zeros(3), np.array([np.inf, 0.0, 1.0]),
                np.array([np.nan, 1.0, 1.0]), np.full(6, 1e200)[3:]]
    with np.errstate(over="ignore"):  # (the overflowing square, in both)
        for vector in vectors:
            expected = float(np.linalg.norm(vector))
            assert np.array_equal(_norm(vector), expected, equal_nan=True), vector
    # A length rounded otherwise would fail here: math.hypot, for one, differs somewhere.
    assert any(math.hypot(*v) != float(np.linalg.norm(v)) for v in vectors[:2000])

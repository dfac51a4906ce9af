"""firmware_model.metrics.directed_max against the plain k-d tree query it replaces."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from firmware_model.metrics import densify, directed_max


def test_directed_max_equals_the_full_query() -> None:
    # Densely sampled strokes with jumps between them, a stray far point, repeated points
    # and two curves far apart (the slow case for a full query), both ways round.
    rng = np.random.default_rng(7)
    t = np.linspace(0.0, 6.0, 40)
    strokes = [np.column_stack([t, np.sin(t) + k]) + rng.normal(0, 0.01, (40, 2)) for k in range(3)]
    a = densify(strokes, 0.002)
    a = np.vstack([a, a[:50], [[30.0, -4.0]]])
    b = densify([np.column_stack([t, np.cos(t) + 5.0]), np.array([[0.0, 0.0], [0.0, 0.0]])], 0.003)
    for src, dst in ((a, b), (b, a), (a[::7], a), (b[:1], b)):
        assert directed_max(src, dst) == float(cKDTree(dst).query(src)[0].max())

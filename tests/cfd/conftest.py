"""Shared fixtures of the CFD ingest tests: the hand-written files and the values they hold.

Every hand-written two-segment fixture encodes the same rule, so one function states what any
of them must read as: at time step k (t = 0.01 k s) segment s carries the total force
(s + 0.1 k, -(10 s + k), 0.5 k) N, split into pressure (s + 0.1 (k - 1), -(10 s + k - 1), 0.5 k)
and viscous (0.1, -1, 0) N.
"""

from pathlib import Path

import numpy as np
import pytest

FIXTURES = Path(__file__).resolve().parent.parent / "fixtures" / "cfd"
GEOMETRY = FIXTURES / "geometry_two_segments.json"


def rule_force(steps, part: str = "total") -> np.ndarray:
    """Return ``(n_time, 2, 3)`` forces [N] of the fixture rule at the given time steps."""
    k = np.asarray(steps, dtype=float)[:, None]
    s = np.array([1.0, 2.0])[None, :]
    if part == "viscous":
        return np.broadcast_to(np.array([0.1, -1.0, 0.0]), (k.size, 2, 3)).copy()
    shift = 1.0 if part == "pressure" else 0.0
    return np.stack([s + 0.1 * (k - shift), -(10 * s + k - shift), 0.5 * k + 0 * s], axis=-1)


@pytest.fixture
def fixtures() -> Path:
    return FIXTURES


@pytest.fixture
def geometry() -> Path:
    return GEOMETRY


@pytest.fixture
def rule():
    return rule_force

"""Shared fixtures of the simulator tests."""

import pytest

from dragfit.coefficients import load_table
from dragfit.sim import SwimmerParameters


@pytest.fixture(scope="session")
def params():
    return SwimmerParameters()


@pytest.fixture(scope="session")
def strip():
    return load_table("strip")

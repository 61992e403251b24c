import sys
from pathlib import Path

import pytest

# the independent references live in tests/reference/ (importable as `reference.<name>`), the
# structures the tests build in tests/builders.py
sys.path.insert(0, str(Path(__file__).parent))

from stickslip import Harmonic, seed_2dof  # noqa: E402


@pytest.fixture(scope="session")
def seed():
    return seed_2dof()


@pytest.fixture(scope="session")
def seed_input():
    """The seed's Fig. 2 case: A = 20 mm, omega = 5 rad/s."""
    return Harmonic(0.02, 5.0)

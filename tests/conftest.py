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


def _precompile_if_cold(config, n_items):
    """A broad run on a cold kernel cache compiles every kernel family first, in parallel
    processes (`stickslip.precompile`); a run of a few tests compiles only what those use, as
    they run."""
    if n_items < 100:
        return
    from stickslip.precompile import is_precompiled, precompile

    if is_precompiled():
        return
    tr = config.pluginmanager.get_plugin("terminalreporter")
    say = tr.write_line if tr is not None else (lambda line: None)
    say("stickslip: the kernel cache is cold: compiling every kernel family in parallel first")
    precompile(progress=lambda line: say(f"stickslip: {line}"))


def pytest_collection_finish(session):
    # under pytest-xdist (the default, see pyproject.toml) the controller collects nothing
    # and decides below, before it hands out the first test; its workers never do
    if not hasattr(session.config, "workerinput"):
        _precompile_if_cold(session.config, len(session.items))


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_node_collection_finished(node, ids):
    _precompile_if_cold(node.config, len(ids))

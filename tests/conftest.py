"""Test tiers (pyproject.toml: markers and addopts).

A plain `python -m pytest tests` runs the unit tests and the small end-to-end
workflow runs. Two tiers need minutes and are left out unless asked for:
`-m slow` and `-m slurm` (`.ci/run` runs every tier; `-m ""` all at once). The end
of a run says how many tests of each tier it left out, so none is left out
silently.

A test is `slow` when it says so (`@pytest.mark.slow`) or when it uses one of the
fixtures below: each is a long workflow run, and every test that reads it pays
for it. Marking by fixture keeps a new test of such a run in its tier.
"""

from __future__ import annotations

import pytest

# module -> fixtures that are a long workflow run (module scope: run once)
SLOW_FIXTURES = {
    "test_predict.py": {"run"},  # classifiers, final models and predict on the tiny config
    "test_published_layouts.py": {"uw300", "trilingual72"},  # the example configs end to end
}
TIERS = ("slurm", "slow")  # a test marked both counts as slurm

_left_out: dict[str, int] = {}


@pytest.hookimpl(tryfirst=True)  # before `-m` deselects by marker
def pytest_collection_modifyitems(config, items: list[pytest.Item]) -> None:
    for item in items:
        slow = SLOW_FIXTURES.get(item.path.name, set())
        if slow & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.slow)


def pytest_deselected(items: list[pytest.Item]) -> None:
    for item in items:
        tier = next((t for t in TIERS if item.get_closest_marker(t)), None)
        if tier is not None:
            _left_out[tier] = _left_out.get(tier, 0) + 1


def pytest_terminal_summary(terminalreporter, exitstatus, config) -> None:
    if _left_out:
        tiers = ", ".join(f"{n} {tier} (-m {tier})" for tier, n in sorted(_left_out.items()))
        terminalreporter.write_line(f"tests of other tiers not run here: {tiers}; .ci/run runs every tier")


@pytest.fixture(scope="session")
def plugin_run(tmp_path_factory):
    """The tiny workflow with the example plug-in, final models and `predict`,
    finished once for every module that reads it (test_plugins.py, and
    test_rerun_matrix.py's dry runs on a copy): (workdir, plug-in file, config args)."""
    from test_plugins import finished_plugin_run

    return finished_plugin_run(tmp_path_factory.mktemp("plugin"))

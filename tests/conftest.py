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

"""The suite's two xdist workers: the tests that start a local Ray stay on one of them.

Two local Rays at once on two cores slow each other down. `--dist loadgroup` keeps the `xdist_group("ray")` tests
together by giving their node ids an `@ray` suffix, which pytest-xdist 3.8 cannot add under pytest 9.2
(pytest-xdist#1386): the tests then spread over both workers and nothing says so. This test says so.
"""

import os

import pytest


@pytest.mark.xdist_group("ray")
def test_the_ray_group_reaches_the_scheduler(request):
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        pytest.skip("one test process (-n 0): there is nothing to group")
    if not request.config.getvalue("loadgroup"):  # What pytest-xdist's worker reads to add the suffix.
        pytest.skip("not --dist loadgroup: the suite's groups are not asked for")
    assert request.node.nodeid.endswith("@ray"), (
        f"node id {request.node.nodeid!r} has no @ray suffix, so --dist loadgroup spreads the Ray tests over "
        "both workers (pytest-xdist#1386 under pytest 9.2): install requirements-dev.txt's pytest"
    )

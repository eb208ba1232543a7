"""Fixtures shared by the test modules."""

import pytest

from analysis import find_force_chains


def _reference(snapshot, **kwargs):
    from analysis.reference import reference_force_chains

    return reference_force_chains(snapshot, **kwargs)


@pytest.fixture(params=["fast", "reference"])
def finder(request):
    """Both implementations of the method: every analytic case must hold for each."""
    return find_force_chains if request.param == "fast" else _reference

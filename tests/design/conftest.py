"""Fixtures of the design tests."""

import pytest
from _design_random import CASES


@pytest.fixture(params=CASES, ids=[f"seed{s}-n{n}-m{m}" for s, n, m in CASES])
def case(request):
    return request.param

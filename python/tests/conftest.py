# pytest setup for the lvi_slam bindings: the module comes from PYTHONPATH (CTest sets it to
# <build>/python; by hand: PYTHONPATH=build/python python3 -m pytest python/tests).
import pytest


@pytest.fixture(scope="session")
def lvi():
    import lvi_slam
    return lvi_slam

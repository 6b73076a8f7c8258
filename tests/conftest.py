import numpy as np
import pytest

from erg_drake.model.robot import make_panda_plant, panda_limits


@pytest.fixture(scope="session")
def limits():
    return panda_limits(make_panda_plant())


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)

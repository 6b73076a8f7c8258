import numpy as np
import pytest

from erg_drake.model.body import franka_body
from erg_drake.model.robot import make_panda_plant, panda_limits


@pytest.fixture(scope="session")
def limits():
    return panda_limits(make_panda_plant())


@pytest.fixture(scope="module")
def drake_arm():
    """A plant holding only the Panda, a scratch context and Franka's body capsules."""
    plant = make_panda_plant()
    return plant, plant.CreateDefaultContext(), franka_body()


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)

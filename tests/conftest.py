import os

os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("BIPED_SLIP_TEST", "1")

import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def default_gait():
    from biped_slip.template.gait import find_periodic_gait

    return find_periodic_gait(10.0, touchdown_angle=0.33)

import numpy as np
import pytest

import vfc_pin as vfc

PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")


@pytest.fixture(scope="session")
def arm():
    return vfc.paper_arm()


@pytest.fixture(scope="session")
def panda():
    return vfc.Robot.from_example_robot_data(
        "panda", ee_frame="panda_hand", task_axes="xyz", locked_joints=PANDA_FINGERS
    )


@pytest.fixture(scope="session")
def ur5():
    return vfc.Robot.from_example_robot_data("ur5", ee_frame="tool0", task_axes="xyz")


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)

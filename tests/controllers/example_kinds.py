"""Stabilisers written outside the package for the interface's tests (imported by path:
``example_kinds:HoldPose``; pytest puts this folder on the path, and the Dask workers a test
starts inherit it).
"""

import dataclasses

import numpy as np
from pydrake.systems.primitives import ConstantVectorSource, Gain

from coman_drake._internal.config import Config, Field
from coman_drake.controllers import Stabilizer


@dataclasses.dataclass
class HoldPoseParams(Config):
    """Attributes: lean_rad: an offset added to both sagittal ankles, rad."""

    lean_rad: float = Field(0.0, "rad", "[-0.2, 0.2]")


class HoldPose(Stabilizer):
    """The standing pose held by the SEA (plus an ankle lean); no feedback."""

    NAME = "hold_pose"
    Params = HoldPoseParams
    DIAGNOSTICS = (("pose", "y0"),)

    def Build(self, loop, params):
        """A constant source of the references."""
        q = np.asarray(loop.start.standing_q, dtype=float).copy()
        q[[5, 11]] += params.lean_rad
        return loop.AddSystem("pose", ConstantVectorSource(q)).get_output_port()


class ComIkHold(Stabilizer):
    """The paper's COM IK as a building block: the standing COM target, the feet still."""

    NAME = "com_ik_hold"
    DIAGNOSTICS = (("com_ik", "ik_residual"),)

    def Build(self, loop, params):
        """The COM IK on a constant COM target."""
        com = loop.AddSystem("com_target", ConstantVectorSource(
            np.array([0.0, 0.0, loop.start.com_height_m])))
        return loop.AddComIk(com.get_output_port()).GetOutputPort("joint_position_reference")


class WrongSize(Stabilizer):
    """Writes 3 references, not 12."""

    NAME = "wrong_size"

    def Build(self, loop, params):
        """Three references: refused."""
        return loop.AddSystem("three", ConstantVectorSource(np.zeros(3))).get_output_port()


class ReadsTruth(Stabilizer):
    """Asks for the ground truth, which a stabiliser may not read."""

    NAME = "reads_truth"

    def Build(self, loop, params):
        """Reads the truth: refused."""
        port = loop.Sensor("true_com_W")
        gain = loop.AddSystem("g", Gain(3, 0.0))
        loop.builder.Connect(port, gain.get_input_port())
        return gain.get_output_port()


NOT_A_STABILIZER = 42

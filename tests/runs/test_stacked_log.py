"""StackedLog: many signals through one logger, split back into their own arrays."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from coman_drake.runs.stacked_log import StackedLog


def test_each_signal_comes_back_as_its_own_array_as_a_logger_of_its_own_records_it():
    builder = DiagramBuilder()
    a = builder.AddSystem(ConstantVectorSource([1.0, 2.0]))
    b = builder.AddSystem(ConstantVectorSource([3.0, 4.0, 5.0]))
    stacked = StackedLog(builder, {"a": a.get_output_port(), "b": b.get_output_port()}, 0.1)
    alone = LogVectorOutput(b.get_output_port(), builder, 0.1)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.35)
    context = simulator.get_context()
    log = stacked.Read(context)
    assert set(log) == {"a", "b", "t"}
    np.testing.assert_allclose(log["t"], [0.0, 0.1, 0.2, 0.3])
    np.testing.assert_array_equal(log["a"], np.tile([1.0, 2.0], (4, 1)))
    np.testing.assert_array_equal(log["b"], alone.FindLog(context).data().T)


def test_nothing_to_log_is_refused():
    with pytest.raises(ValueError, match="no signals"):
        StackedLog(DiagramBuilder(), {}, 0.1)

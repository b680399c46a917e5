"""Stability maps of the reduced loop: the spectral radius over (K_d, B_d) per control period
and sensor delay (figures: :func:`coman_drake.plotting.PlotStabilityMaps`).
"""

import copy

import numpy as np

from coman_drake.analysis.common import AXES, AxisIndex
from coman_drake.analysis.linearization import Equilibrium, LinearizeDiscrete
from coman_drake.analysis.reduced_loop import AxisBlocks, MakeReducedLoop, _Params
from coman_drake.analysis.reduced_model import ReducedPendulumParams
from coman_drake.analysis.state import StateAxes
from coman_drake.stabilizer.admittance_controller import AdmittanceParams


def StabilityMap(desired_stiffness_grid, desired_damping_grid, period_s: float = 0.001,
                 delay_ticks: int = 0, discretization: str = "consistent", axis="y",
                 pendulum_params: ReducedPendulumParams = None,
                 admittance_params: AdmittanceParams = None) -> np.ndarray:
    """Spectral radius of one axis of the reduced loop over a (K_d, B_d) grid.

    The other axis keeps the gains of ``admittance_params`` (it does not change this axis's
    eigenvalues at the upright equilibrium: the axes are decoupled there).

    Args:
        desired_stiffness_grid: K_d values, N·m/rad (> 0).
        desired_damping_grid: B_d values, N·m·s/rad (>= 0).
        period_s: control period T, s.
        delay_ticks: sensor delay, control periods.
        discretization: the law's form (``AdmittanceParams.discretization``).
        axis: ``"x"`` or ``"y"``.
        pendulum_params: the plant (default ``ReducedPendulumParams()``).
        admittance_params: the other controller fields (default ``AdmittanceParams()``).

    Returns:
        Array of shape (len(desired_damping_grid), len(desired_stiffness_grid)): the spectral radius
        per tick at [i, j] = (B_d[i], K_d[j]); NaN where the law is undefined (the literal and rigid
        forms need K_d T + B_d − B > 0, eq. 10).
    """
    k = AxisIndex(axis)
    base_p, base_a = _Params(pendulum_params, admittance_params, discretization=discretization)
    rho = np.full((len(desired_damping_grid), len(desired_stiffness_grid)), np.nan)
    for i, damping in enumerate(desired_damping_grid):
        for j, stiffness in enumerate(desired_stiffness_grid):
            params = copy.deepcopy(base_a)
            params.desired_stiffness[k] = float(stiffness)
            params.desired_damping[k] = float(damping)
            try:
                diagram = MakeReducedLoop(base_p, params, period_s, delay_ticks)
            except ValueError:
                uses_eq10 = params.enabled and (params.discretization == "paper" or not params.elastic)
                if not uses_eq10:
                    raise
                continue  # eq. 10's denominator K_d T + B_d − B <= 0: undefined, left NaN
            A, _ = LinearizeDiscrete(diagram, Equilibrium(diagram))
            block = AxisBlocks(A, StateAxes(diagram))[AXES[k]]
            rho[i, j] = np.max(np.abs(np.linalg.eigvals(block)))
    return rho


#: Default (K_d, B_d) grids of ``PlotStabilityMaps`` per axis, N·m/rad and N·m·s/rad.
MAP_GRIDS = {"x": (np.linspace(50.0, 1200.0, 12), np.linspace(10.0, 600.0, 12)),
             "y": (np.linspace(10.0, 300.0, 12), np.linspace(5.0, 150.0, 12))}


__all__ = ["MAP_GRIDS", "StabilityMap"]

"""The walking law linearised per support phase on the reduced model of Fig. 2.

Eq. 5 renders the desired spring-damper (K_d, B_d) exactly when its K_s and B are the robot's
(eq. 4). They are Fig. 3's, identified on both feet; while walking, one foot carries the robot
half of the time, and the identification per support phase (:mod:`coman_drake.runs.
walking_sysid`) finds a quarter of Fig. 3's stiffness laterally and under half sagittally on one
foot, with less damping. This module closes the reduced pendulum (``ReducedPendulum``, with the
phase's identified stiffness and damping) with the walking scenarios' law (``AdmittanceController``
in the measured form, its rate filter, and the COM filter extension's low-pass and matched
equilibrium) and linearises the loop per phase and axis:

- double support: the pendulum has Fig. 3's K_s and B, the law's own (eq. 5 matched);
- single support, the paper's law: the same law on the one-foot plant;
- single support, the law's action scaled by an authority g in [0, 1] about q0 (the support
  authority extension), over a grid of g.

For each, the slowest closed-loop mode of each axis: its per-tick modulus, its continuous
decay rate σ = −Re(log z)/T (1/s) and its damping ratio. With the authority, the g that returns
the one-foot loop to rest fastest — the largest decay rate of its slowest mode — is read off the
grid per axis (``best_authority``): that is a value of g from the model and the identification,
not from a walking run.

Linear, about the upright rest with q0 = 0 on a flat plate; the plate's motion, the gait's
sway, the contact switching and the feet's edges are not in it.
"""

import copy

import numpy as np

from coman_drake._internal.systems import CheckPair
from coman_drake.analysis.common import AXES
from coman_drake.analysis.linearization import Equilibrium, LinearizeDiscrete
from coman_drake.analysis.reduced_loop import AxisBlocks, ContinuousEquivalent, MakeReducedLoop
from coman_drake.analysis.reduced_model import ReducedPendulumParams
from coman_drake.analysis.state import StateAxes
from coman_drake.stabilizer.admittance_controller import AdmittanceParams

#: The robot's stiffness on one foot about the Σ_B origin, [about x, about y], N·m/rad: the
#: medians of the identification (``runs.walking_sysid.IdentifySupportStiffness``) on the eight
#: walking training baselines (constant slopes, seeds 0-7) of the shipped controller (ranges
#: 637-834 / 76-92; docs: decisions, the one-foot authority).
ONE_FOOT_STIFFNESS_NM_PER_RAD = (747.0, 89.0)
#: Its damping on one foot, [about x, about y], N·m·s/rad (the same fit; the sagittal median,
#: −0.9, is clipped to 0).
ONE_FOOT_DAMPING_NMS_PER_RAD = (34.9, 0.0)
#: The authority grid of :func:`SupportPhaseModes`, [0, 1] in steps of 0.02.
AUTHORITY_GRID = tuple(round(0.02 * k, 2) for k in range(51))
#: The COM low-pass's states, [x, y, z, started]: the COM's x moves with the angle about y.
_COM_FILTER_AXES = {"com_filter": ("y", "x", None, None)}


def _SlowestModes(law, pendulum_params, filters, authority, period_s):
    """Per axis, the slowest closed-loop mode of one reduced loop: a dict per axis.

    ``filters``: (the COM low-pass's cut-off, the matched equilibrium's), Hz; ``authority``:
    None (the law in full) or the one-foot authority [g, g] on one foot (w = 1).
    """
    com_filter_hz, match_hz = filters
    diagram = MakeReducedLoop(pendulum_params, law, period_s, com_filter_hz=com_filter_hz,
                              support_weight_l=None if authority is None else 1.0,
                              support_authority=authority, equilibrium_match_hz=match_hz)
    A, _ = LinearizeDiscrete(diagram, Equilibrium(diagram))
    blocks = AxisBlocks(A, StateAxes(diagram, _COM_FILTER_AXES))
    out = {}
    for axis in AXES:
        z = np.linalg.eigvals(blocks[axis])
        z = z[np.abs(z) > 1e-9]  # the filters' and delays' exact zeros carry no mode
        slowest = z[np.argmax(np.abs(z))]
        s = complex(ContinuousEquivalent(np.array([slowest]), period_s)[0])
        zeta = -s.real / abs(s) if abs(s) > 0 else 1.0
        out[axis] = {"modulus": float(abs(slowest)), "decay_rate_1_per_s": float(-s.real),
                     "frequency_hz": float(abs(s.imag) / (2.0 * np.pi)),
                     "damping_ratio": float(zeta)}
    return out


def SupportPhaseModes(admittance_params: AdmittanceParams, com_filter_hz: float = 0.0,
                      one_foot_stiffness=ONE_FOOT_STIFFNESS_NM_PER_RAD,
                      one_foot_damping=ONE_FOOT_DAMPING_NMS_PER_RAD,
                      inertia_kgm2: float = ReducedPendulumParams.inertia_kgm2,
                      authorities=AUTHORITY_GRID, period_s: float = 0.001,
                      equilibrium_match_hz: float = 0.0) -> dict:
    """The walking law's slowest mode per support phase and axis on the reduced model.

    Args:
        admittance_params: the walking law (a scenario's ``controller.admittance`` with its
            pendulum length resolved, ``diagram.AdmittanceParamsOf``: gains, the measured form,
            its rate filter); its ``physical_stiffness``/``_damping`` (Fig. 3) are the
            double-support plant's.
        com_filter_hz: the walking diagram's COM low-pass (the COM filter extension's
            ``cutoff_hz``), Hz; 0: none.
        one_foot_stiffness: the one-foot K_s [x, y], N·m/rad (> 0).
        one_foot_damping: the one-foot B [x, y], N·m·s/rad (>= 0).
        inertia_kgm2: the pendulum's inertia about the Σ_B origin, kg·m² (> 0): one number,
            or ``[about x, about y]`` (e.g. ``runs.sysid.PendulumInertia`` of the walking
            scenario: the model's own, in the walking pose). Default: the reduced model's,
            coman_facts.md §6.
        authorities: the grid of g in [0, 1] for the authority scan.
        period_s: the control period, s.
        equilibrium_match_hz: the COM filter's matched equilibrium, Hz (its cut-off when its
            ``match_equilibrium``); 0: none.

    Returns:
        ``{"double_support": modes, "single_support_paper": modes,
        "single_support_authority": {"authority": [g…], "x": [modes…], "y": [modes…]},
        "best_authority": {"x": g, "y": g}}``, where ``modes`` is ``{axis: {"modulus",
        "decay_rate_1_per_s", "frequency_hz", "damping_ratio"}}`` of the slowest mode (per
        tick, 1/s, Hz, −). ``best_authority`` per axis is the grid's g with the largest decay
        rate of the one-foot loop's slowest mode.
    """
    grid = [float(g) for g in authorities]
    if not grid or any(not 0.0 <= g <= 1.0 for g in grid):
        raise ValueError(f"authorities = {authorities!r}: a non-empty grid within [0, 1]")
    inertia = (CheckPair("inertia_kgm2", inertia_kgm2, positive=True)
               if isinstance(inertia_kgm2, (list, tuple, np.ndarray)) else [inertia_kgm2] * 2)
    for field in ("length_m", "mass_kg"):
        if getattr(admittance_params, field) is None:
            raise ValueError(f"admittance_params.{field} = None: give the law with its pendulum "
                             "length and mass resolved for the robot's model and pose "
                             "(coman_drake.diagram.AdmittanceParamsOf)")
    law = copy.deepcopy(admittance_params).validate()
    filters = (com_filter_hz, equilibrium_match_hz)
    result, by_inertia = {}, {}
    for k, axis in enumerate(AXES):  # each axis from the loop with its own inertia
        if inertia[k] not in by_inertia:  # one set of loops per distinct inertia
            by_inertia[inertia[k]] = _Cases(law, filters, one_foot_stiffness,
                                            one_foot_damping, inertia[k], grid, period_s)
        for case, modes in by_inertia[inertia[k]].items():
            result.setdefault(case, {})[axis] = modes[axis]
    scan = result.pop("single_support_authority")
    result["single_support_authority"] = {"authority": grid, **scan}
    result["best_authority"] = {
        axis: grid[int(np.argmax([m["decay_rate_1_per_s"] for m in scan[axis]]))]
        for axis in AXES}
    return result


def _Cases(law, filters, one_foot_stiffness, one_foot_damping, inertia_kgm2, grid,
           period_s) -> dict:
    """Every case of :func:`SupportPhaseModes` with one inertia: {case: {axis: modes}}, the
    authority scan as {axis: [modes per g]}.
    """
    plant = dict(inertia_kgm2=inertia_kgm2, mass_kg=law.mass_kg, length_m=law.length_m,
                 gravity_mps2=law.gravity_mps2)
    both = ReducedPendulumParams(physical_stiffness=list(law.physical_stiffness),
                                 physical_damping=list(law.physical_damping), **plant)
    one = ReducedPendulumParams(physical_stiffness=list(one_foot_stiffness),
                                physical_damping=list(one_foot_damping), **plant)
    cases = {
        "double_support": _SlowestModes(law, both, filters, None, period_s),
        "single_support_paper": _SlowestModes(law, one, filters, None, period_s)}
    scan = {axis: [] for axis in AXES}
    for g in grid:
        modes = _SlowestModes(law, one, filters, [g, g] if g < 1.0 else None, period_s)
        for axis in AXES:
            scan[axis].append(modes[axis])
    cases["single_support_authority"] = scan
    return cases



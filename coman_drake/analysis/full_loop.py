"""The whole closed loop of Fig. 7 (plant, sensors, SEA, every block; 119 states with the package
defaults) at quiet standing: its fixed point (:func:`QuietStanding`), its AutoDiff Jacobian beside central finite
differences (:func:`LinearizeFullLoop`, :func:`LinearizeFullLoopFD`), the neutral directions of
the free robot and the dominant modes.
"""


import copy
import dataclasses

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator

from coman_drake.analysis.linearization import _DiscreteMap
from coman_drake.analysis.reduced_loop import ContinuousEquivalent
from coman_drake.analysis.state import GetDiscreteState, SetDiscreteState, StateLabels, _StatefulSystems
from coman_drake.diagram import MakeStabilizationDiagram, SetInitialState
from coman_drake.robot.sensor_faults import SensingParams
from coman_drake.robot.sensors import ComanSensors_
from coman_drake.scenario import Scenario

#: Central-difference step of the full loop's rows through the contact solver (state units; see
#: ``LinearizeFullLoopFD``). Measured at quiet standing, plant rows against AutoDiff: 6.5e-5 at
#: 1e-4, 9e-6 at 1e-5, 6e-7 at 3e-6, 2e-6 at 1e-6 (the solver's tolerance); 0.6 at 3e-4 and above.
FULL_LOOP_FD_STEP = 3e-6

#: A mode counts as neutral when |z − 1| is below this and its eigenvector lies in the span of
#: ``NeutralDirections`` (cosine above ``_NEUTRAL_ALIGNMENT``).
NEUTRAL_TOL = 1e-7
_NEUTRAL_ALIGNMENT = 0.9

#: The diagram output read as "the COM" by the mode table and the release fit (Σ_B, m).
_COM_PORT = "coman.true_com_B"


def _GroupOffsets(diagram) -> dict:
    """{system name: offset of its entries in the diagram's discrete state}."""
    offsets, start = {}, 0
    for system, size in _StatefulSystems(diagram):
        offsets[system.get_name()] = start
        start += size
    return offsets


def _FloatingQuaternions(diagram) -> list:
    """Index arrays (4) of the quaternion entries of every free body of every plant in the state."""
    offsets = _GroupOffsets(diagram)
    out = []
    for system in diagram.GetSystems():
        if isinstance(system, MultibodyPlant) and system.get_name() in offsets:
            for index in sorted(system.GetFloatingBaseBodies()):
                body = system.get_body(index)
                if body.has_quaternion_dofs():
                    start = offsets[system.get_name()] + body.floating_positions_start()
                    out.append(np.arange(start, start + 4))
    return out


def NeutralDirections(diagram, context) -> tuple:
    """State directions no force of the standing loop restores, for each free body of each plant.

    A free-floating robot standing on a flat plate by friction alone can be moved rigidly along
    the plate and turned about the vertical without changing any force (SAP's friction has no
    position memory: stiction is a regularised, viscous-like law), and its quaternion's norm does
    not enter the dynamics (Drake normalises it; q' = q + T N(q) v keeps any scale at rest). Per
    free body with a quaternion, four directions of the whole discrete state: ``x`` and ``y``
    (translation, m), ``yaw`` (rotation about the world vertical through the body origin,
    dq = ½ ẑ ⊗ q per rad) and ``quaternion_norm`` (dq = q). Every other entry of the state
    (sensors, controller) is left unchanged, as the blocks see the robot relative to its feet.

    Returns:
        (R, names): R (n × k) the directions as columns, names the ``"<body>:<direction>"`` labels.
    """
    offsets = _GroupOffsets(diagram)
    n = GetDiscreteState(context).size
    columns, names = [], []
    for system in diagram.GetSystems():
        if not isinstance(system, MultibodyPlant) or system.get_name() not in offsets:
            continue
        q = system.GetPositions(system.GetMyContextFromRoot(context))
        for index in sorted(system.GetFloatingBaseBodies()):
            body = system.get_body(index)
            if not body.has_quaternion_dofs():
                continue
            start = offsets[system.get_name()] + body.floating_positions_start()
            w, x, y, z = q[body.floating_positions_start():body.floating_positions_start() + 4]
            for name, entries in (("x", {4: 1.0}), ("y", {5: 1.0}),
                                  ("yaw", dict(enumerate(0.5 * np.array([-z, -y, x, w])))),
                                  ("quaternion_norm", dict(enumerate([w, x, y, z])))):
                column = np.zeros(n)
                for k, value in entries.items():
                    column[start + k] = value
                columns.append(column)
                names.append(f"{body.name()}:{name}")
    return (np.column_stack(columns) if columns else np.zeros((n, 0))), names


def _NeutralMatch(evals, evecs, R) -> list:
    """Per eigenpair, (indices of the neutral directions it matches, cosine), or None.

    A mode is neutral when |z − 1| < NEUTRAL_TOL and the plant-position part of its eigenvector
    (the entries where R is nonzero) lies in the span of R (cosine > ``_NEUTRAL_ALIGNMENT``); the
    other entries (forces resampled after a shift, in N) are left out of the comparison, their
    units being unrelated.
    """
    if R.shape[1] == 0:
        return [None] * len(evals)
    support = np.nonzero(np.any(R != 0, axis=1))[0]
    Q, _ = np.linalg.qr(R[support])
    out = []
    for z, v in zip(evals, evecs.T):
        part = v[support]
        norm = np.linalg.norm(part)
        if abs(z - 1.0) >= NEUTRAL_TOL or norm == 0:
            out.append(None)
            continue
        cosine = np.linalg.norm(Q.T @ part) / norm
        if cosine <= _NEUTRAL_ALIGNMENT:
            out.append(None)
            continue
        shares = np.abs(R[support].T @ part) / np.linalg.norm(R[support], axis=0)
        out.append((tuple(int(j) for j in np.argsort(-shares)[:2 if abs(z.imag) > 0 else 1]),
                    float(cosine)))
    return out


def _FixedPoint(diagram, context, max_steps: int = 8, tol: float = 1e-7) -> dict:
    """Newton steps towards x* = f(x*) that keep the neutral directions (``NeutralDirections``).

    The loop's fixed points form a family (the robot anywhere on the plate, at any yaw); plain
    Newton (``Equilibrium``) wanders along it through the near-singular A − I (0.1 m across the
    plate and the quaternion off the unit sphere, measured). Here each step solves
    (A − I) P ξ = −(f(x) − x) by least squares with P an orthonormal basis of the complement of the
    neutral directions, and renormalises the quaternions.

    Returns:
        dict with ``x`` (the fixed point), ``residual`` (max |f(x) − x| there, state units),
        ``initial_residual`` and ``steps``; ``context`` is modified to hold x.
    """
    discrete_map = _DiscreteMap(diagram, context)
    x = GetDiscreteState(context)
    R, _ = NeutralDirections(diagram, context)
    if R.shape[1]:
        U, _, _ = np.linalg.svd(R, full_matrices=True)
        P = U[:, R.shape[1]:]
    else:
        P = np.eye(x.size)
    quaternions = _FloatingQuaternions(diagram)
    residual = discrete_map.Step(x) - x
    initial = float(np.max(np.abs(residual), initial=0.0))
    steps = 0
    while np.max(np.abs(residual), initial=0.0) > tol and steps < max_steps:
        A, _ = discrete_map.Jacobian(x)
        xi = np.linalg.lstsq((A - np.eye(x.size)) @ P, -residual, rcond=None)[0]
        x = x + P @ xi
        for index in quaternions:
            x[index] /= np.linalg.norm(x[index])
        residual = discrete_map.Step(x) - x
        steps += 1
    SetDiscreteState(context, x)
    return {"x": x, "residual": float(np.max(np.abs(residual), initial=0.0)),
            "initial_residual": initial, "steps": steps}


def QuietStanding(scenario=None, settle_s: float = 1.0, newton_steps: int = 8, tol: float = 1e-7,
                  prebuild=None):
    """The closed loop of Fig. 7 (``MakeStabilizationDiagram``) at its quiet-standing fixed point.

    Simulates ``settle_s`` from the scenario's initial state, then refines the state to the fixed
    point of one tick with ``_FixedPoint`` (2-3 Newton steps). After 1 s the robot still rings in
    its lightly damped leg modes (40 Hz and 21 Hz, ζ ≈ 0.005: |v| ≈ 0.03 rad/s); the Jacobian taken
    there has a spurious growing mode (|z| = 1.0000045), which the fixed point does not have.

    ``prebuild`` is passed to ``MakeStabilizationDiagram`` (to add or export what an analysis
    reads); a diagram input it exports and leaves unconnected is fixed at zero.

    Returns:
        (diagram, context, info): ``info`` as ``_FixedPoint`` plus ``settle_s``,
        ``max_velocity_settled`` (max |v| of the plant after ``settle_s``) and ``wall_s``
        (``build_and_simulate``, ``fixed_point``).
    """
    import time

    t0 = time.perf_counter()
    scenario = Scenario(duration_s=settle_s) if scenario is None else scenario
    # The linearisation uses ideal sensing: the faults block (noise, delays, faults) is left out
    # (DESIGN §7; its random source and time windows have no Jacobian).
    scenario = dataclasses.replace(scenario, sensing=SensingParams())
    diagram = MakeStabilizationDiagram(scenario, prebuild=prebuild)
    context = diagram.CreateDefaultContext()
    for i in range(diagram.num_input_ports()):
        port = diagram.get_input_port(i)
        if not port.HasValue(context):
            port.FixValue(context, np.zeros(port.size()))
    SetInitialState(diagram, context, scenario)
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    simulator.AdvanceTo(settle_s)
    plant = diagram.GetSubsystemByName("plant")
    v = plant.GetVelocities(plant.GetMyContextFromRoot(context))
    t1 = time.perf_counter()
    info = _FixedPoint(diagram, context, newton_steps, tol)
    info["settle_s"] = float(settle_s)
    info["max_velocity_settled"] = float(np.max(np.abs(v)))
    info["wall_s"] = {"build_and_simulate": t1 - t0, "fixed_point": time.perf_counter() - t1}
    return diagram, context, info


def _ModeShape(v, labels, plant_q, com_jacobian):
    """Top plant coordinates of a mode and its COM displacement, the shape scaled to max |q_j| = 1."""
    q = v[plant_q]
    k = int(np.argmax(np.abs(q)))
    scaled = v / q[k] if abs(q[k]) > 0 else v
    top = np.argsort(-np.abs(scaled[plant_q]))[:4]
    dofs = [[labels[plant_q[j]], float(np.real(scaled[plant_q[j]]))] for j in top]
    com = np.abs(com_jacobian @ scaled) if com_jacobian is not None else np.full(3, np.nan)
    return dofs, com


def _ComAxis(com) -> str:
    """``"sagittal"`` (COM along x), ``"lateral"`` (along y) or ``"internal"`` (COM still)."""
    horizontal = np.hypot(com[0], com[1])
    if not np.isfinite(horizontal) or horizontal < 1e-3:  # < 1 mm per rad of the largest joint
        return "internal"
    if com[0] >= 2.0 * com[1]:
        return "sagittal"
    if com[1] >= 2.0 * com[0]:
        return "lateral"
    return "mixed"


def FullLoopModes(A, period_s: float, labels, R=None, com_jacobian=None) -> list:
    """Every mode of a full-loop Jacobian, largest modulus first, conjugate pairs listed once.

    Args:
        A: the one-tick Jacobian (n × n).
        period_s: the tick T, s.
        labels: ``StateLabels`` of the diagram (plant coordinates named ``plant/<joint>_q`` ...).
        R: ``NeutralDirections`` (n × k) or None.
        com_jacobian: ∂(COM in Σ_B)/∂x (3 × n) or None.

    Returns:
        A list of dicts: ``eigenvalue`` [re, im] (per tick), ``modulus``, ``s`` [re, im]
        (log(z)/T, 1/s), ``frequency_hz`` (|Im s|/2π), ``natural_frequency_hz`` (|s|/2π),
        ``damping_ratio`` (−Re s/|s|; 1 for real poles), ``time_constant_s`` (−1/Re s; inf for a
        neutral mode), ``neutral`` (bool), ``dofs`` (the four plant coordinates with the largest
        share, scaled to the largest = 1: rad or m), ``com_displacement_m`` (|ΔCOM| x, y, z for
        that shape) and ``axis`` (``_ComAxis``).
    """
    evals, evecs = np.linalg.eig(A)
    R = np.zeros((A.shape[0], 0)) if R is None else R
    neutral = _NeutralMatch(evals, evecs, R)
    plant_q = [i for i, name in enumerate(labels) if name.startswith("plant/")
               and not name.split("/")[1].endswith(("_w", "_v", "_wx", "_wy", "_wz", "_vx", "_vy",
                                                     "_vz"))]
    modes = []
    for i in np.argsort(-np.abs(evals), kind="stable"):
        z = evals[i]
        if z.imag < 0 and np.any(np.isclose(evals, np.conj(z), rtol=0, atol=1e-12 * max(1, abs(z)))):
            continue  # the conjugate of a listed pair
        s = complex(ContinuousEquivalent(z, period_s))
        wn = abs(s)
        dofs, com = _ModeShape(evecs[:, i], labels, plant_q, com_jacobian)
        finite = np.isfinite(wn) and wn > 0
        modes.append({
            "eigenvalue": [float(z.real), float(z.imag)], "modulus": float(abs(z)),
            "s": [float(s.real), float(s.imag)] if finite else None,
            "frequency_hz": float(abs(s.imag) / (2 * np.pi)) if finite else None,
            "natural_frequency_hz": float(wn / (2 * np.pi)) if finite else None,
            "damping_ratio": float(-s.real / wn) if finite else None,
            "time_constant_s": float(-1.0 / s.real) if finite and s.real < 0 else None,
            "neutral": neutral[i] is not None,
            "neutral_directions": list(neutral[i][0]) if neutral[i] is not None else None,
            "dofs": dofs, "com_displacement_m": [float(c) for c in com],
            "axis": _ComAxis(com)})
    return modes


def _RowGroups(diagram, labels):
    """(rows through the contact solver, the plant's velocity rows).

    The rows of every MultibodyPlant and of every ``ComanSensors`` (its F/T state samples the
    reaction forces) pass through the contact solve.
    """
    contact, velocity = [], []
    offsets = _GroupOffsets(diagram)
    for system, size in _StatefulSystems(diagram):
        start = offsets[system.get_name()]
        if isinstance(system, (MultibodyPlant, ComanSensors_[float])):
            contact += list(range(start, start + size))
        if isinstance(system, MultibodyPlant):
            velocity += list(range(start + system.num_positions(), start + size))
    return contact, velocity


def LinearizeFullLoopFD(diagram, context, h: float = FULL_LOOP_FD_STEP, h_blocks: float = 1e-6,
                        max_h: float = 1e-2):
    """Central finite differences of the full loop's tick, with the steps its two kinds of rows need.

    Measured at quiet standing (tests/test_analysis.py): no single step serves every row.

    - Rows through the contact solver (the plant, and the sensors' F/T memory, which samples the
      reaction forces): step ``h``. A column whose effect on the contact solve is small reads
      exactly zero there: SAP accepts its warm start when the momentum residual is already below
      its tolerance (relative 1e-6, ``SapSolverParameters``, not settable from pydrake), so ±h give
      bit-identical velocities (the SEA motor velocities at 1e-5 rad/s, for instance). Such a
      column is retried at 10 h, 100 h ... (at most ``max_h``) until the plant's velocities change
      on both sides (with one side still in the dead zone the difference reads half the slope:
      the admittance's COM memory at 3e-6, with the servo gains of the walking calibration);
      there it matches AutoDiff to 1e-10. With the retries the plant rows agree with AutoDiff to
      6e-7 at h = 3e-6 (9e-6 at 1e-5, 2e-6 at 1e-6); a plain central difference at 1e-5 is 7e-5
      off (the dead-zone columns) and at 3e-4 60 % off (the positional columns leave the sole
      contacts' smooth range: each sphere is compressed 2e-5 m).
    - Every other row (SEA, estimator, admittance, attitude, COM IK): step ``h_blocks``. The COM
      IK's Newton step is strongly curved in the admittance's q0 memory (gain ~800 per rad): at
      1e-5 those rows are 8e-4 off, at 1e-6 7e-9.

    Args:
        diagram: the closed loop (``MakeStabilizationDiagram``), as ``LinearizeDiscreteFD``.
        context: its float context at the operating point.
        h: step for the rows through the contact solver.
        h_blocks: step for the other rows.
        max_h: largest step of a retried (dead-zone) column.

    Returns:
        (A, info): A (n × n), info with ``h``, ``h_blocks``, ``max_h``, ``escalated_columns``
        ({label: step used} for the retried columns that then moved the plant),
        ``unresolved_columns`` (labels whose ±max_h still left the plant's velocities
        bit-identical: the tick's plant update does not depend on them — AutoDiff gives exact
        zeros for most — or too weakly for SAP's tolerance; their contact rows read 0) and
        ``contact_rows`` (labels of the rows taken at ``h``).
    """
    x0 = GetDiscreteState(context)
    step = _DiscreteMap(diagram, context).Step
    labels = StateLabels(diagram)
    contact, velocity = _RowGroups(diagram, labels)
    others = np.setdiff1d(np.arange(x0.size), contact)
    A = np.zeros((x0.size, x0.size))
    escalated, unresolved = {}, []
    base = step(x0)
    for j in range(x0.size):
        e = np.zeros(x0.size)
        e[j] = 1.0
        column = (step(x0 + h_blocks * e) - step(x0 - h_blocks * e)) / (2.0 * h_blocks)
        A[others, j] = column[others]
        hj = h
        while True:
            plus, minus = step(x0 + hj * e), step(x0 - hj * e)
            # Both sides must move off the unperturbed solve: with one side inside SAP's dead
            # zone the central difference reads half the slope.
            moved = np.any(plus[velocity] != base[velocity]) and \
                np.any(minus[velocity] != base[velocity])
            if moved or hj >= max_h or not velocity:
                break
            hj = min(10.0 * hj, max_h)
        A[contact, j] = ((plus - minus) / (2.0 * hj))[contact]
        if velocity and not moved:
            unresolved.append(labels[j])
        elif hj != h:
            escalated[labels[j]] = float(hj)
    return A, {"h": float(h), "h_blocks": float(h_blocks), "max_h": float(max_h),
               "escalated_columns": escalated, "unresolved_columns": unresolved,
               "contact_rows": [labels[i] for i in contact]}


def LinearizeFullLoop(scenario=None, settle_s: float = 1.0, h: float = FULL_LOOP_FD_STEP,
                      h_blocks: float = 1e-6, dominant_count: int = 12) -> dict:
    """Linearises the whole closed loop (plant, sensors, SEA and every Fig. 7 block) about quiet
    standing, by AutoDiff of its discrete update and by central finite differences.

    The operating point is the loop's fixed point (``QuietStanding``). The reported Jacobian ``A``
    is the AutoDiff one, every row of it: all blocks convert to AutoDiffXd, and once the plant's
    PD gains are restored on the converted copy (``CopyPdControllerGains``: Drake 1.51's scalar
    conversion drops them — the cause of the earlier 5 % / 10 % mismatch of the plant and F/T
    rows) the AutoDiff tick equals the float one and its Jacobian agrees with the finite
    differences of ``LinearizeFullLoopFD`` to their own accuracy (~1e-6), on every system's rows.

    Spectrum: four eigenvalues are 1 to ~1e-10 — the neutral directions of a free robot standing
    by friction on a flat plate (``NeutralDirections``: x, y, yaw, quaternion norm). They are
    listed in ``neutral_modes``, not hidden; ``spectral_radius_excluding_neutral`` is the radius
    over every other mode. The slowest of those are friction creep modes (SAP's regularised
    stiction lets the feet slide slowly; time constants 30-1400 s), then the controller's.

    Args:
        scenario: the scenario (default: flat, still platform, the package defaults).
        settle_s: simulated time before the fixed-point refinement (s).
        h: finite-difference step of the rows through the contact solver; 0/None: no FD.
        h_blocks: finite-difference step of the other rows.
        dominant_count: number of non-neutral modes in ``dominant_modes``.

    Returns:
        dict with

        - ``state_dim``; ``spectral_radius`` (finite-difference matrix, as the CLI labels it; the
          AutoDiff one without FD), ``spectral_radius_fd``, ``spectral_radius_autodiff``,
          ``spectral_radius_excluding_neutral`` (AutoDiff; neutral modes left out),
          ``neutral_modes`` (every such eigenvalue, modulus, the ``directions`` it lies along) and
          ``neutral_directions`` (names);
        - ``autodiff_vs_fd_rel_err`` (‖A_ad − A_fd‖_F / ‖A_fd‖_F, whole matrix),
          ``autodiff_vs_fd_rel_err_by_system`` (each system's rows, all columns),
          ``autodiff_vs_fd_max_abs_err``, ``fd_steps`` (``LinearizeFullLoopFD`` info),
          ``autodiff_in_unresolved_fd_columns_max`` (max |A_ad| over the contact rows of the
          columns the differences could not resolve: what they miss there);
        - ``jacobian_source`` (per system, where its rows of ``A`` come from: ``"autodiff"`` for
          all), ``autodiff_workarounds`` (PD gains restored), ``autodiff_value_err``
          (max |f_ad(x*) − f(x*)|);
        - ``operating_point`` (``QuietStanding`` info without the state);
        - ``dominant_modes`` (the ``dominant_count`` non-neutral modes of largest modulus,
          ``FullLoopModes``), ``sagittal_modes`` / ``lateral_modes`` (modes with a time constant
          from 5 ticks to 10 s moving the COM along x / y, largest COM motion first, four each);
        - ``timing_s`` (wall, s): ``build_and_simulate`` (build + ``settle_s`` simulated),
          ``fixed_point``, ``autodiff``, ``finite_differences``, ``linearisation`` (the three
          after the simulation) and ``total``;
        - ``labels``, ``A`` (= ``A_autodiff``), ``A_autodiff``, ``A_fd`` (None without h),
          ``com_jacobian`` (∂COM_B/∂x, 3 × n), ``x0``.
    """
    import time

    t0 = time.perf_counter()
    diagram, context, info = QuietStanding(scenario, settle_s)
    t1 = time.perf_counter()
    x0 = info.pop("x")
    discrete_map = _DiscreteMap(diagram, context)
    A_ad, f_ad = discrete_map.Jacobian(x0)
    t2 = time.perf_counter()
    A_fd, fd_info = LinearizeFullLoopFD(diagram, context, h, h_blocks) if h else (None, None)
    t3 = time.perf_counter()
    period = diagram.GetSubsystemByName("plant").time_step()
    labels = StateLabels(diagram)
    R, neutral_names = NeutralDirections(diagram, context)
    C, _ = discrete_map.OutputJacobian(_COM_PORT, x0)
    modes = FullLoopModes(A_ad, period, labels, R, C)
    moduli = np.abs(np.linalg.eigvals(A_ad))
    neutral = []
    for m in modes:
        if m["neutral"]:
            entry = {"eigenvalue": m["eigenvalue"], "modulus": m["modulus"],
                     "directions": [neutral_names[j] for j in m["neutral_directions"]]}
            neutral += [entry] * (2 if abs(m["eigenvalue"][1]) > 0 else 1)  # a pair counts twice
    result = {
        "state_dim": int(A_ad.shape[0]),
        "spectral_radius_autodiff": float(np.max(moduli)),
        "spectral_radius_excluding_neutral": float(max(m["modulus"] for m in modes
                                                       if not m["neutral"])),
        "neutral_modes": neutral, "neutral_directions": neutral_names,
        "jacobian_source": {system.get_name(): "autodiff" for system, _ in
                            _StatefulSystems(diagram)},
        "autodiff_workarounds": [f"PD gains restored on the AutoDiff copy: {name}"
                                 for name in discrete_map.restored_gains],
        "autodiff_value_err": float(np.max(np.abs(f_ad - discrete_map.Step(x0)))),
        "operating_point": info,
        "dominant_modes": [m for m in modes if not m["neutral"]][:dominant_count],
        "fd_steps": fd_info,
        "timing_s": {"build_and_simulate": info["wall_s"]["build_and_simulate"],
                     "fixed_point": info["wall_s"]["fixed_point"], "autodiff": t2 - t1,
                     "finite_differences": t3 - t2,
                     "linearisation": info["wall_s"]["fixed_point"] + (t3 - t1),
                     "total": t3 - t0},
        "labels": labels, "A": A_ad, "A_autodiff": A_ad, "A_fd": A_fd, "com_jacobian": C,
        "x0": x0,
    }
    slow = [m for m in modes if not m["neutral"] and m["time_constant_s"] is not None
            and 5.0 * period <= m["time_constant_s"] < 10.0]
    for axis, k in (("sagittal", 0), ("lateral", 1)):
        chosen = [m for m in slow if m["axis"] == axis]
        result[f"{axis}_modes"] = sorted(chosen, key=lambda m: -m["com_displacement_m"][k])[:4]
    result["spectral_radius_fd"] = None
    result["autodiff_vs_fd_rel_err"] = result["autodiff_vs_fd_max_abs_err"] = None
    result["autodiff_vs_fd_rel_err_by_system"] = None
    result["spectral_radius"] = result["spectral_radius_autodiff"]
    if A_fd is not None:
        result["spectral_radius_fd"] = float(np.max(np.abs(np.linalg.eigvals(A_fd))))
        result["spectral_radius"] = result["spectral_radius_fd"]
        result["autodiff_vs_fd_rel_err"] = float(np.linalg.norm(A_ad - A_fd) / np.linalg.norm(A_fd))
        result["autodiff_vs_fd_max_abs_err"] = float(np.max(np.abs(A_ad - A_fd)))
        by_system = {}
        for system in dict.fromkeys(name.split("/")[0] for name in labels):
            rows = [i for i, name in enumerate(labels) if name.startswith(system + "/")]
            ref = np.linalg.norm(A_fd[rows])
            by_system[system] = float(np.linalg.norm((A_ad - A_fd)[rows]) / max(ref, 1e-300))
        result["autodiff_vs_fd_rel_err_by_system"] = by_system
        contact = [labels.index(name) for name in fd_info["contact_rows"]]
        unresolved = [labels.index(name) for name in fd_info["unresolved_columns"]]
        result["autodiff_in_unresolved_fd_columns_max"] = float(
            np.max(np.abs(A_ad[np.ix_(contact, unresolved)]), initial=0.0))
    return result


def FullLoopGainMap(desired_stiffness_grid, desired_damping_grid, axis: str = "y",
                    scenario: Scenario = None, settle_s: float = 1.0) -> dict:
    """The whole closed loop's stability about quiet standing over a (K_d, B_d) grid of one
    axis (``LinearizeFullLoop`` per point, AutoDiff only): the full-model counterpart of the
    reduced loop's ``StabilityMap``, to set beside a gains sweep (the ``gains_y`` sweep).

    Args:
        desired_stiffness_grid: K_d values of ``axis``, N·m/rad.
        desired_damping_grid: B_d values of ``axis``, N·m·s/rad.
        axis: ``"x"`` or ``"y"``.
        scenario: the base scenario (default: flat, still platform, the package defaults).
        settle_s: simulated time before the fixed-point refinement, s.

    Returns:
        ``rho`` (len(B) × len(K): the spectral radius per tick without the neutral modes, NaN
        where the robot fell while settling), ``top_frequency_hz`` (the largest mode's
        frequency), ``stiffness``, ``damping``, ``axis``.
    """
    k = {"x": 0, "y": 1}[axis]
    base = Scenario(duration_s=settle_s) if scenario is None else scenario
    rho = np.full((len(desired_damping_grid), len(desired_stiffness_grid)), np.nan)
    freq = np.full_like(rho, np.nan)
    for i, damping in enumerate(desired_damping_grid):
        for j, stiffness in enumerate(desired_stiffness_grid):
            scenario_ij = copy.deepcopy(base)
            scenario_ij.controller.admittance.desired_stiffness[k] = float(stiffness)
            scenario_ij.controller.admittance.desired_damping[k] = float(damping)
            result = LinearizeFullLoop(scenario_ij, settle_s=settle_s, h=None)
            radius = result["spectral_radius_excluding_neutral"]
            if radius > 10.0:  # the robot left quiet standing while settling: no fixed point
                continue
            rho[i, j] = radius
            freq[i, j] = result["dominant_modes"][0].get("frequency_hz", np.nan)
    return {"rho": rho, "top_frequency_hz": freq, "axis": axis,
            "stiffness": [float(v) for v in desired_stiffness_grid],
            "damping": [float(v) for v in desired_damping_grid]}


def FormatModes(modes, count: int = None) -> str:
    """A text table of ``FullLoopModes`` entries (or ``LinearizeFullLoop`` mode lists)."""
    lines = [f"{'|z|':>11s} {'f [Hz]':>7s} {'zeta':>6s} {'tau [s]':>9s} {'axis':9s} "
             f"{'COM x,y [m/unit]':>17s}  main coordinates"]
    for m in modes[:count]:
        tau = m["time_constant_s"]
        dofs = ", ".join(f"{name.split('/')[-1]} {value:+.2f}" for name, value in m["dofs"][:3])
        lines.append(f"{m['modulus']:11.8f} {m['frequency_hz'] or 0.0:7.2f} "
                     f"{m['damping_ratio'] if m['damping_ratio'] is not None else float('nan'):6.3f} "
                     f"{tau if tau is not None else float('inf'):9.3g} {m['axis']:9s} "
                     f"{m['com_displacement_m'][0]:8.4f},{m['com_displacement_m'][1]:8.4f}  {dofs}")
    return "\n".join(lines)

"""Helpers shared by tests/stabilizer/test_admittance_controller.py and test_admittance_measured_rate.py.

Imported as ``admittance_helpers``: tests/stabilizer/ has no ``__init__.py``, so pytest's default (prepend)
import mode puts tests/stabilizer/ on ``sys.path`` when it loads conftest.py and the test files.
"""

import math

import numpy as np

PORTS_IN = (("equilibrium", 2), ("terrain_inclination", 2), ("wrench_l", 6), ("wrench_r", 6),
            ("sensor_position_l", 3), ("sensor_position_r", 3))
PORTS_OUT = (("pendulum_angle", 2), ("com_position", 3), ("resultant_torque", 2))
#: The extra input of the ``measured_rate`` discretization (after the six of PORTS_IN).
COM_MEASURED = ("com_measured", 3)
G = 9.81
from coman_drake.stabilizer.admittance_controller import (  # noqa: E402
    DefaultPendulumLength,
    DefaultPendulumMass,
)

#: l, m: the pendulum length a block takes when ``AdmittanceParams.length_m`` is None (the
#: model's standing COM height).
L_COM = DefaultPendulumLength()


#: m, kg: the mass a block takes when ``AdmittanceParams.mass_kg`` is None (the model's).
M_MODEL = DefaultPendulumMass()


def Mass(p) -> float:
    """m, kg, of AdmittanceParams ``p``: its ``mass_kg``, or the block's default when None."""
    return M_MODEL if p.mass_kg is None else p.mass_kg


def Length(p) -> float:
    """l, m, of AdmittanceParams ``p``: its ``length_m``, or the block's default when None."""
    return L_COM if p.length_m is None else p.length_m


def FixInputs(system, context, q0=(0.0, 0.0), alpha=(0.0, 0.0), w_l=(0.0,) * 6, w_r=(0.0,) * 6,
              r_l=(0.0, 0.0725, -0.065), r_r=(0.0, -0.0725, -0.065), com=None):
    """Fixes every input port; ``com`` is the ``com_measured`` input of a measured_rate block.

    A block with that port gets ``com`` (the upright COM (0, 0, L_COM) when None); on a block
    without it ``com`` must be None.
    """
    ports, values = PORTS_IN, (q0, alpha, w_l, w_r, r_l, r_r)
    if system.HasInputPort(COM_MEASURED[0]):
        ports = PORTS_IN + (COM_MEASURED,)
        values = values + ((0.0, 0.0, L_COM) if com is None else com,)
    elif com is not None:
        raise ValueError("com given for a block without a com_measured input")
    for (name, _), value in zip(ports, values):
        system.GetInputPort(name).FixValue(context, np.asarray(value, dtype=float))


def Tick(system, context):
    """Reads this tick's outputs, then stores the update (one control period)."""
    out = {name: system.GetOutputPort(name).Eval(context).copy() for name, _ in PORTS_OUT}
    x = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
    context.SetDiscreteState(x)
    return out, x


def ComFromAngles(q, z):
    """A COM at height z in Σ_B whose pendulum angles [about x, about y] are q (eq. 25's map)."""
    return np.array([z * math.tan(q[1]), -z * math.tan(q[0]), z])


def Eq24(w_l, w_r, r_l, r_r):
    w_l, w_r = np.asarray(w_l), np.asarray(w_r)
    return (w_l[:3] + w_r[:3] + np.cross(r_l, w_l[3:]) + np.cross(r_r, w_r[3:]))[:2]


def Eq25Literal(theta, length_m=L_COM):
    tx, ty = math.tan(theta[0]), math.tan(theta[1])
    z = length_m * math.cos(math.atan2(math.sqrt(tx ** 2 + ty ** 2), 1.0))
    return np.array([z * ty, z * math.tan(-theta[0]), z])


def RandomInputs(rng):
    return dict(q0=rng.uniform(-0.1, 0.1, 2), alpha=rng.uniform(-0.15, 0.15, 2),
                w_l=np.concatenate([rng.uniform(-3, 3, 3), rng.uniform(-10, 10, 2),
                                    [rng.uniform(40, 110)]]),
                w_r=np.concatenate([rng.uniform(-3, 3, 3), rng.uniform(-10, 10, 2),
                                    [rng.uniform(40, 110)]]),
                r_l=np.array([0.0, 0.0725, -0.065]) + rng.uniform(-0.01, 0.01, 3),
                r_r=np.array([0.0, -0.0725, -0.065]) + rng.uniform(-0.01, 0.01, 3))


def WrenchesWithResultant(rng, tau_xy):
    """Random feet wrenches and sensor positions whose eq. 24 resultant is ``tau_xy``."""
    inputs = RandomInputs(rng)
    w_l, w_r, r_l, r_r = (inputs[k] for k in ("w_l", "w_r", "r_l", "r_r"))
    rest = w_r[:2] + (np.cross(r_l, w_l[3:]) + np.cross(r_r, w_r[3:]))[:2]
    w_l[:2] = tau_xy - rest
    return dict(w_l=w_l, w_r=w_r, r_l=r_l, r_r=r_r)


# --- AutoDiff --------------------------------------------------------------------------------------

def OperatingPoint(system, seed, initialised=True):
    """A float context at a fixed-seed operating point (random state and inputs).

    A measured_rate block (one with a com_measured input) also draws its filtered rates
    (qdot_filt, the last two memories) in ±0.5 rad/s and a COM at 0.33 m from random angles.
    """
    rng = np.random.default_rng(seed)
    context = system.CreateDefaultContext()
    n = len(system.state_names())
    flag = [1.0 if initialised else 0.0]
    if system.HasInputPort(COM_MEASURED[0]):
        x = np.concatenate([rng.uniform(-0.05, 0.05, 2), rng.uniform(-5, 5, 2),
                            rng.uniform(-0.05, 0.05, n - 7), rng.uniform(-0.5, 0.5, 2), flag])
        context.SetDiscreteState(x)
        FixInputs(system, context, com=ComFromAngles(rng.uniform(-0.1, 0.1, 2), 0.33),
                  **RandomInputs(rng))
    else:
        x = np.concatenate([rng.uniform(-0.05, 0.05, 2), rng.uniform(-5, 5, 2),
                            rng.uniform(-0.05, 0.05, n - 5), flag])
        context.SetDiscreteState(x)
        FixInputs(system, context, **RandomInputs(rng))
    return context


def Flatten(system, context):
    x = context.get_discrete_state_vector().CopyToVector()
    u = [system.get_input_port(i).Eval(context) for i in range(system.num_input_ports())]
    return np.concatenate([x] + u)


def Unflatten(system, context, z):
    n = context.get_discrete_state_vector().size()
    context.SetDiscreteState(z[:n])
    start = n
    for i in range(system.num_input_ports()):
        size = system.get_input_port(i).size()
        system.get_input_port(i).FixValue(context, z[start:start + size])
        start += size


def Outputs(system, context):
    """The discrete update followed by every output, as one vector."""
    update = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
    return np.concatenate([update] + [system.get_output_port(i).Eval(context)
                                      for i in range(system.num_output_ports())])


def AutoDiffAndCentralJacobians(system, context, h=1e-6):
    """(J, J_fd): the Jacobian of :func:`Outputs` w.r.t. [state, inputs] by AutoDiff of the
    system's AutoDiffXd copy, and by central differences with steps h·max(1, |z_j|).
    """
    from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, InitializeAutoDiff

    z = Flatten(system, context)
    ad = system.ToScalarType[AutoDiffXd]()
    ad_context = ad.CreateDefaultContext()
    Unflatten(ad, ad_context, InitializeAutoDiff(z).ravel())
    J = ExtractGradient(Outputs(ad, ad_context))
    J_fd = np.empty_like(J)
    for j in range(z.size):
        dz = np.zeros(z.size)
        dz[j] = h * max(1.0, abs(z[j]))
        Unflatten(system, context, z + dz)
        plus = Outputs(system, context)
        Unflatten(system, context, z - dz)
        minus = Outputs(system, context)
        J_fd[:, j] = (plus - minus) / (2 * dz[j])
    Unflatten(system, context, z)
    return J, J_fd


# --- the reduced 1-DOF model of Fig. 2 -------------------------------------------------------------

I_PIVOT, KS_Y, B_Y, MGL = 2.7, 217.0, 3.5, M_MODEL * 9.81 * L_COM


class ReducedPendulum:
    """Sagittal pendulum of eq. 1 with θ_d held over each period (RK4 substeps).

    I q̈ = τ_ext + m g l sin q + K_s(θ_m − q) − B q̇, where θ_m is the applied reference: θ_d
    itself (an ideal position source), or θ_d through a first-order servo lag
    θ̇_m = (θ_d − θ_m)/``servo_lag_s``. The F/T torque is the spring's τ = K_s(θ_m − q) (eq. 6),
    optionally with the damper, − B q̇. The kinematics measure the COM l·(sin q, 0, cos q).
    """

    def __init__(self, q=0.0, v=0.0, theta=0.0, measure_damper=False, substeps=4,
                 servo_lag_s=0.0):
        self.q, self.v, self.theta = q, v, theta
        self.measure_damper, self.substeps, self.lag = measure_damper, substeps, servo_lag_s

    def Torque(self):
        """The F/T torque about y, N·m."""
        return KS_Y * (self.theta - self.q) - (B_Y * self.v if self.measure_damper else 0.0)

    def Com(self):
        """The COM in Σ_B, m."""
        return L_COM * np.array([math.sin(self.q), 0.0, math.cos(self.q)])

    def Advance(self, theta_d, tau_ext, T):
        """Holds θ_d over one period T under the external torque ``tau_ext``."""
        h, lag = T / self.substeps, self.lag

        def f(y):
            q, v, th = y
            return np.array([v, (tau_ext + MGL * math.sin(q) + KS_Y * (th - q) - B_Y * v)
                             / I_PIVOT, (theta_d - th) / lag if lag > 0 else 0.0])

        y = np.array([self.q, self.v, self.theta if lag > 0 else theta_d])
        for _ in range(self.substeps):
            k1 = f(y)
            k2 = f(y + 0.5 * h * k1)
            k3 = f(y + 0.5 * h * k2)
            k4 = f(y + h * k3)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        self.q, self.v, self.theta = y


def ReducedLoopSpectrum(system, state_keys, servo_lag_s=0.0, T=0.001, h=1e-7,
                        measure_damper=False):
    """Eigenvalues of the linearised one-tick map of the reduced loop (``ReducedPendulum`` about
    y closed with the admittance ``system``), by central differences.

    The map's state is [q, q̇, (θ_m with a servo lag), the block's ``state_keys`` entries]; the
    block's other states are zero and its ``initialised`` flag 1. The pendulum's torque feeds
    ``wrench_l``; its COM feeds ``com_measured`` when the block has that input.
    """
    names = system.state_names()
    idx = [names.index(k) for k in state_keys]
    context = system.CreateDefaultContext()
    FixInputs(system, context, r_l=(0, 0, 0), r_r=(0, 0, 0))
    n_plant = 3 if servo_lag_s > 0 else 2
    has_com = system.HasInputPort("com_measured")

    def step(z):
        x = np.zeros(len(names))
        x[idx], x[-1] = z[n_plant:], 1.0
        context.SetDiscreteState(x)
        theta_m = z[2] if servo_lag_s > 0 else x[names.index("theta_d_y")]
        plant = ReducedPendulum(z[0], z[1], theta_m, measure_damper, 20, servo_lag_s)
        system.GetInputPort("wrench_l").FixValue(context, np.array([0, plant.Torque(), 0, 0, 0, 0]))
        if has_com:
            system.GetInputPort("com_measured").FixValue(context, plant.Com())
        new = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
        plant.Advance(new[names.index("theta_d_y")], 0.0, T)
        return np.concatenate([[plant.q, plant.v, plant.theta][:n_plant], new[idx]])

    n = n_plant + len(idx)
    J = np.column_stack([(step(h * e) - step(-h * e)) / (2 * h) for e in np.eye(n)])
    return np.linalg.eigvals(J)

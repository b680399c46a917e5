"""The admittance law's equations, one function each (paper eqs. 5, 7, 10-13, 24, 25).

The block (:mod:`coman_drake.stabilizer.admittance_controller`) reads its ports and state and
calls these per axis. Each discretisation of the law is a function of its own, beside the
equation it discretises; all are scalar-generic (``sin``, ``tan``, ``sqrt`` are the scalar
type's). Per axis, with T the control period:

- :func:`ThetaPaper`: eqs. 10 and 11 literally (the paper's form), τ̇ as a backward difference;
- :func:`ThetaRigid`: eqs. 10 and 12 (the rigid robot, K_s → ∞);
- :func:`ThetaConsistent`: eq. 5 with q and q̇ estimated by eq. 7 against the reference actually
  applied over the last period;
- :func:`ThetaMeasuredRate`: eq. 5 with q from eq. 7 and q̇ measured by the kinematics;
- :func:`ThetaMeasured`: eq. 5 with q and q̇ measured by the kinematics (IMU and link-side
  encoders) — the form the closed loop of the full model runs (decision record: the measured
  discretisation).

The coefficients are computed once per axis by :func:`Eq5Coefficients` and
:func:`Eq10Coefficients`.
"""


def ResultantTorque(w_l, w_r, r_l, r_r) -> list:
    """Eq. 24: τ_{x,y} = (τ_l + τ_r + r_l × f_l + r_r × f_r)_{x,y}, N·m.

    Args:
        w_l: [τx, τy, τz, fx, fy, fz] the ground exerts through the left foot, about its F/T
            sensor origin, in Σ_B (N·m, N).
        w_r: the same for the right foot.
        r_l: the left sensor origin in Σ_B, m.
        r_r: the right sensor origin in Σ_B, m.
    """
    return [w_l[0] + w_r[0] + (r_l[1] * w_l[5] - r_l[2] * w_l[4])
            + (r_r[1] * w_r[5] - r_r[2] * w_r[4]),
            w_l[1] + w_r[1] + (r_l[2] * w_l[3] - r_l[0] * w_l[5])
            + (r_r[2] * w_r[3] - r_r[0] * w_r[5])]


def ComReference(theta, length_m, tan, sqrt) -> list:
    """Eq. 25: the COM reference p_BCom_B (m) of pendulum angles θ_d [about x, about y].

    z_d = l·cos(atan2(sqrt(tan²θx + tan²θy), 1)) written as l / sqrt(1 + tan²θx + tan²θy)
    (cos(atan2(r, 1)) = 1/sqrt(1 + r²)), which is smooth at θ_d = 0 (sqrt(r²) has an infinite
    derivative there under AutoDiff); x_d = z_d tan θy, y_d = z_d tan(−θx).
    """
    tan_x, tan_y = tan(theta[0]), tan(theta[1])
    z_d = length_m / sqrt(1.0 + tan_x * tan_x + tan_y * tan_y)
    return [z_d * tan_y, -z_d * tan_x, z_d]


def Eq5Coefficients(Kd, Bd, Ks, B) -> tuple:
    """(K_d/K_s, (K_s − K_d)/K_s, (B_d − B)/K_s, 1/K_s): eq. 5's coefficients of one axis."""
    return (Kd / Ks, (Ks - Kd) / Ks, (Bd - B) / Ks, 1.0 / Ks)


def Eq10Coefficients(Kd, Bd, Ks, B, T) -> tuple:
    """Eq. 10's T/(K_d T + B_d − B) and (B_d − B)/(K_d T + B_d − B), and eqs. 11-12's K_d,
    B_d − B, (K_d − K_s)/K_s, (B_d − B)/K_s, 1/K_s, of one axis.
    """
    return (T / (Kd * T + Bd - B), (Bd - B) / (Kd * T + Bd - B), Kd, Bd - B,
            (Kd - Ks) / Ks, (Bd - B) / Ks, 1.0 / Ks)


def ThetaPaper(c, q0, q0_dot, tau, tau_prev, theta_prev, alpha, mgl, inv_T, sin):
    """Eqs. 10 and 11 literally: θ_d(i) = (T A + (B_d − B) θ_d(i−1)) / (K_d T + B_d − B) with
    A = K_d q0 + (B_d − B) q̇0 + ((K_d − K_s)/K_s) τ + ((B_d − B)/K_s) τ̇ − τ_g, τ̇ = (τ(i) −
    τ(i−1))/T and τ_g at q = θ_d(i−1) − τ/K_s (eqs. 7, 13). ``c``: :func:`Eq10Coefficients`.
    """
    c_A, c_theta, Kd, dB, c_tau, c_taud, inv_Ks = c
    tau_dot = (tau - tau_prev) * inv_T
    tau_g = mgl * sin(theta_prev - tau * inv_Ks + alpha)  # eq. 13
    A = Kd * q0 + dB * q0_dot + c_tau * tau + c_taud * tau_dot - tau_g  # eq. 11
    return c_A * A + c_theta * theta_prev  # eq. 10


def ThetaRigid(c, q0, q0_dot, tau, theta_prev, alpha, mgl, sin):
    """Eqs. 10 and 12 (the rigid robot): A = K_d q0 + (B_d − B) q̇0 − τ − τ_g with τ_g at
    q = θ_d(i−1) (eq. 13 in the limit K_s → ∞ that eq. 12 takes). ``c``:
    :func:`Eq10Coefficients`.
    """
    c_A, c_theta, Kd, dB = c[:4]
    tau_g = mgl * sin(theta_prev + alpha)  # eq. 13 with K_s → ∞
    A = Kd * q0 + dB * q0_dot - tau - tau_g  # eq. 12
    return c_A * A + c_theta * theta_prev  # eq. 10


def ThetaConsistent(c, q0, q0_dot, tau, theta_prev, qhat_prev, alpha, mgl, inv_T, sin):
    """Eq. 5 with q and q̇ estimated by eq. 7 against the reference applied over the last
    period: q̂ = θ_d(i−1) − τ/K_s, q̂̇ = (q̂ − q̂(i−1))/T; returns (θ_d, q̂).

    θ_d = (K_d/K_s) q0 + ((K_s − K_d)/K_s) q̂ + ((B_d − B)/K_s)(q̇0 − q̂̇) − τ_g/K_s, τ_g at q̂.
    ``c``: :func:`Eq5Coefficients`.
    """
    c_q0, c_q, c_v, inv_Ks = c
    qhat = theta_prev - tau * inv_Ks  # eq. 7, applied reference
    qhat_dot = (qhat - qhat_prev) * inv_T
    tau_g = mgl * sin(qhat + alpha)  # eq. 13
    return c_q0 * q0 + c_q * qhat + c_v * (q0_dot - qhat_dot) - tau_g * inv_Ks, qhat  # eq. 5


def MeasuredRate(q, q_prev, q_dot_prev, rate_gain, inv_T):
    """q̇ measured: the backward difference of the kinematic q through the first-order low-pass
    of gain a (``rate_filter_hz``; a = 1: unfiltered), q̇ = q̇(i−1) + a ((q − q(i−1))/T − q̇(i−1)).
    """
    return q_dot_prev + rate_gain * ((q - q_prev) * inv_T - q_dot_prev)


def ThetaMeasuredRate(c, q0, q0_dot, tau, theta_prev, q_dot, alpha, mgl, sin):
    """Eq. 5 with q̂ = θ_d(i−1) − τ/K_s (eq. 7) and q̇ measured (:func:`MeasuredRate`).
    ``c``: :func:`Eq5Coefficients`.
    """
    c_q0, c_q, c_v, inv_Ks = c
    qhat = theta_prev - tau * inv_Ks  # eq. 7 (position), applied reference
    tau_g = mgl * sin(qhat + alpha)  # eq. 13
    return c_q0 * q0 + c_q * qhat + c_v * (q0_dot - q_dot) - tau_g * inv_Ks  # eq. 5


def ThetaMeasured(c, q0, q0_dot, q, q_dot, alpha, mgl, sin):
    """Eq. 5 with q and q̇ measured by the kinematics:
    θ_d = (K_d/K_s) q0 + ((K_s − K_d)/K_s) q + ((B_d − B)/K_s)(q̇0 − q̇) − τ_g/K_s, τ_g at q.
    ``c``: :func:`Eq5Coefficients`.
    """
    c_q0, c_q, c_v, inv_Ks = c
    tau_g = mgl * sin(q + alpha)  # eq. 13
    return c_q0 * q0 + c_q * q + c_v * (q0_dot - q_dot) - tau_g * inv_Ks  # eq. 5


__all__ = ["ComReference", "Eq10Coefficients", "Eq5Coefficients", "MeasuredRate",
           "ResultantTorque", "ThetaConsistent", "ThetaMeasured", "ThetaMeasuredRate", "ThetaPaper",
           "ThetaRigid"]

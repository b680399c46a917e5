# Experiment V (paper §3.5, Fig. 16): walking in place on the flat platform. The walking pattern
# (coman_drake.stabilizer.gait; the paper's own, its ref. [10], is not given) sways the COM over
# the stance foot and lifts the other one; the admittance COM is superimposed on the pattern's,
# with the paper's walking gains (K_d 800 / 110 N·m/rad, B_d 400 / 80 N·m·s/rad about x / y) and
# its 2 Hz lateral cut-off of the inclination filter (§3.5). Baseline: --no-stabilizer.
# Why each choice: docs/experiments/exp5.md, docs/decisions/ (the pattern, the rate filter),
# docs/extensions/ (the walking preset, one page per extension).
name: exp5
description: walking in place on the flat platform
duration_s: 29.0
walking:
  enabled: true
  # Ours: 1 s steps, 30 % double support, 2 cm lifts, 4 cm sway, 24 steps.
  pattern: {step_time_s: 1.0, double_support_fraction: 0.3, lift_height_m: 0.02,
            sway_amplitude_m: 0.04, start_time_s: 1.0, start_ramp_s: 1.6, stop_ramp_s: 1.6,
            num_steps: 24}
# Knees bent to 0.8 rad (standing: 0.4), so the COM IK can shift the COM 9 cm sideways with both
# soles flat; the pendulum length is that pose's COM height above Σ_B, read from the model.
robot: {standing: {knee_rad: 0.8}}
controller:
  extensions: walking
  terrain: {cutoff_hz: [2.0, 5.0]}
  admittance: {desired_stiffness: [800.0, 110.0], desired_damping: [400.0, 80.0],
               discretization: measured, rate_filter_hz: 5.0, filter_equilibrium_rate: true}

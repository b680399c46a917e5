# The model-uncertainty Monte Carlo of model_uncertainty.yaml on the whole body: the same design
# about the whole body's own calibration (decision record 0033) — the simulated robot's mass
# ±10 % (the controller keeps the nominal model), servo stiffness ±20 % about the whole body's
# calibrated gains (hip/knee 600, ankle 150, roll/yaw 360 N·m/rad) and sole friction 0.5-1.2,
# drawn per seed. (model_uncertainty.yaml's servo ranges are about the lower body's calibration.)
name: model_uncertainty_whole_body
base: exp4
robot: whole_body
duration_s: 20.0
axes:
  robot.mass_scale: {uniform: [0.9, 1.1]}
  robot.actuators.compliant_kp_Nm_per_rad: {uniform: [480.0, 720.0]}
  robot.actuators.ankle_kp_Nm_per_rad: {uniform: [120.0, 180.0]}
  robot.actuators.stiff_kp_Nm_per_rad: {uniform: [288.0, 432.0]}
  contact.friction_coefficient: {uniform: [0.5, 1.2]}
repeats: 40
seed: 0
baselines: [no_adaptation]

# A Monte Carlo of Exp. IV over model uncertainty: servo stiffness ±20 % about the calibration
# (coman_facts.md / SeaParams) and sole friction 0.5-1.2, drawn per seed. (The robot's mass is
# not yet a scenario field: not swept.)
name: model_uncertainty
base: exp4
duration_s: 20.0
axes:
  robot.actuators.compliant_kp_Nm_per_rad: {uniform: [160.0, 240.0]}
  robot.actuators.ankle_kp_Nm_per_rad: {uniform: [70.4, 105.6]}
  robot.actuators.stiff_kp_Nm_per_rad: {uniform: [376.0, 564.0]}
  contact.friction_coefficient: {uniform: [0.5, 1.2]}
repeats: 40
seed: 0
baselines: [no_adaptation]

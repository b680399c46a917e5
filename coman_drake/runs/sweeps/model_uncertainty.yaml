# A Monte Carlo of Exp. IV over model uncertainty: the simulated robot's mass ±10 %
# (every link's mass and inertia scaled; the controller keeps the nominal model), servo stiffness
# ±20 % about the calibration (SeaParams; coman_facts.md) and sole friction 0.5-1.2, drawn per
# seed. The success rate is reported with its Wilson 95 % interval (coman-drake envelope).
name: model_uncertainty
base: exp4
duration_s: 20.0
axes:
  robot.mass_scale: {uniform: [0.9, 1.1]}
  robot.actuators.compliant_kp_Nm_per_rad: {uniform: [160.0, 240.0]}
  robot.actuators.ankle_kp_Nm_per_rad: {uniform: [70.4, 105.6]}
  robot.actuators.stiff_kp_Nm_per_rad: {uniform: [376.0, 564.0]}
  contact.friction_coefficient: {uniform: [0.5, 1.2]}
repeats: 40
seed: 0
baselines: [no_adaptation]

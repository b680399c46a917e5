# The TRAINING family of walking cases on a constant slope (walking_constant.yaml): every
# walking parameter is chosen on the training families only, and reported on the held-out ones
# (walking_heldout_*.yaml: the same distributions drawn from other seeds).
name: walking_train_constant
base: walking_constant.yaml
axes:
  platform.roll.target_deg: {uniform: [-8.0, 8.0]}
  platform.pitch.target_deg: {uniform: [-15.0, 15.0]}
  walking.pattern.step_time_s: {uniform: [0.8, 1.2]}
  walking.pattern.sway_amplitude_m: {uniform: [0.03, 0.05]}
  walking.pattern.lift_height_m: {uniform: [0.015, 0.03]}
repeats: 8
seed: 0
baselines: [no_stabilizer]

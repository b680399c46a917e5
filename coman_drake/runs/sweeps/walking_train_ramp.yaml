# The TRAINING family of walking cases on ramps of the slope during the walk (walking_ramp.yaml:
# pitch up to ±12° at up to 10°/s, roll up to ±6°); held-out: walking_heldout_ramp.yaml.
name: walking_train_ramp
base: walking_ramp.yaml
axes:
  platform.pitch.target_deg: {uniform: [-12.0, 12.0]}
  platform.pitch.ramp_s: {uniform: [1.2, 6.0]}
  platform.roll.target_deg: {uniform: [-6.0, 6.0]}
  platform.roll.ramp_s: {uniform: [1.2, 6.0]}
  walking.pattern.step_time_s: {uniform: [0.8, 1.2]}
  walking.pattern.sway_amplitude_m: {uniform: [0.03, 0.05]}
  walking.pattern.lift_height_m: {uniform: [0.015, 0.03]}
repeats: 8
seed: 0
baselines: [no_stabilizer]

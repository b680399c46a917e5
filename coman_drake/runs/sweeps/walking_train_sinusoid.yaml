# The TRAINING family of walking cases on a plate pitching and rolling continuously
# (walking_sinusoid.yaml: 5-20° at 0.05-0.3 Hz on both axes); held-out:
# walking_heldout_sinusoid.yaml.
name: walking_train_sinusoid
base: walking_sinusoid.yaml
axes:
  platform.pitch.amplitude_deg: {uniform: [5.0, 20.0]}
  platform.pitch.frequency_hz: {uniform: [0.05, 0.3]}
  platform.roll.amplitude_deg: {uniform: [5.0, 20.0]}
  platform.roll.frequency_hz: {uniform: [0.05, 0.3]}
  walking.pattern.step_time_s: {uniform: [0.8, 1.2]}
  walking.pattern.sway_amplitude_m: {uniform: [0.03, 0.05]}
  walking.pattern.lift_height_m: {uniform: [0.015, 0.03]}
repeats: 8
seed: 0
baselines: [no_stabilizer]

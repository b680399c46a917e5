# Standing on the changing slope (Exp. IV's setting): how large and how fast a pitching platform
# the stabiliser stands on, beside the paper's baseline without equilibrium adaptation. The roll
# is held at 0 so that the map is the pitch's alone.
name: slope_amplitude_frequency
base: exp4
duration_s: 20.0
axes:
  platform.roll.amplitude_deg: [0.0]
  platform.pitch.amplitude_deg: [0.0, 5.0, 10.0, 15.0, 20.0]
  platform.pitch.frequency_hz: {linspace: [0.05, 0.5, 4]}
repeats: 1
baselines: [no_adaptation]

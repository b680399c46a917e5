# Push recovery on a tilted plate: a 0.2 s half-sine push at the COM (forward / sideways
# components, N; impulse = 2/pi * 0.2 s * F) at three slopes reached by a 3 s ramp, beside the
# robot without the stabiliser.
name: push_recovery
base: push_base.yaml
axes:
  platform.pitch.target_deg: [0.0, 5.0, 10.0]
  pushes[0].force_N[0]: [-80.0, -40.0, 40.0, 80.0]
  pushes[0].force_N[1]: [0.0, 40.0]
baselines: [no_stabilizer]

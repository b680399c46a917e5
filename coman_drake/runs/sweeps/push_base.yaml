# The base scenario of push_recovery.yaml: the plate pitches from flat to a slope over 3 s (the
# estimator starts from flat ground, as on the robot), then at 5 s a 0.2 s half-sine push at the
# COM (its force components and the slope are swept); 8 s in all. (Started on an already
# tilted plate, the stabilised robot falls within 0.3 s at 10°: its estimate starts at 0.)
name: push_on_slope
description: a 0.2 s half-sine push at the COM on a plate pitched to a slope over 3 s
duration_s: 8.0
platform:
  pitch: {type: ramp, offset_deg: 0.0, start_s: 0.5, ramp_s: 3.0, target_deg: 0.0}
pushes:
- {start_s: 5.0, duration_s: 0.2, shape: half_sine, force_N: [40.0, 0.0, 0.0]}

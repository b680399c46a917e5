# The base scenario of push_recovery.yaml: standing on a plate tilted by a constant pitch, a
# 0.2 s half-sine push at the COM at 1 s (its force components and the slope are swept).
name: push_on_slope
description: a 0.2 s half-sine push at the COM on a constantly tilted plate
duration_s: 4.0
platform:
  pitch: {type: constant, offset_deg: 0.0}
pushes:
- {start_s: 1.0, duration_s: 0.2, shape: half_sine, force_N: [40.0, 0.0, 0.0]}

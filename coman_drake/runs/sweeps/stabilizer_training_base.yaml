# The base of stabilizer_training.yaml: the plate turns from flat to a slope about both axes
# over 3 s, then at 5 s a 0.2 s half-sine push at the COM; 8 s in all. Its cases (the slopes and
# the push) are none of Exp. I-V's and none of the shipped sweeps' or the COMTEST bench's.
name: stabilizer_training
description: a training case for a stabiliser's gains - a slope about both axes, then a push
duration_s: 8.0
platform:
  pitch: {type: ramp, offset_deg: 0.0, start_s: 0.5, ramp_s: 3.0, target_deg: 0.0}
  roll: {type: ramp, offset_deg: 0.0, start_s: 0.5, ramp_s: 3.0, target_deg: 0.0}
pushes:
- {start_s: 5.0, duration_s: 0.2, shape: half_sine, force_N: [60.0, -30.0, 0.0]}

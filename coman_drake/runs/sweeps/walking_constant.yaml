# The walking families' first kind of case: a constant slope about both axes, reached over 3 s
# before the walk starts (an estimate starting from flat ground on a pre-tilted plate is not the
# paper's protocol), then 24 steps. The scenario the constant-slope families draw their cases
# from: the controller is exp5's.
base: exp5
duration_s: 38.0
platform:
  roll: {type: ramp, start_s: 0.5, ramp_s: 3.0}
  pitch: {type: ramp, start_s: 0.5, ramp_s: 3.0}
walking:
  pattern: {start_time_s: 4.5}

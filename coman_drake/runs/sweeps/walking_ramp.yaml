# The walking families' second kind of case: ramps of the slope during the walk, starting 3 s
# into it. The scenario the ramp families draw their cases from: the controller is exp5's.
base: exp5
duration_s: 34.0
platform:
  roll: {type: ramp, start_s: 4.0}
  pitch: {type: ramp, start_s: 4.0}

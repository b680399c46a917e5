# The walking families' third kind of case: the plate pitching and rolling continuously, both
# axes faded in over 2 s, the roll a quarter period ahead. The scenario the sinusoid families
# draw their cases from: the controller is exp5's.
base: exp5
duration_s: 34.0
platform:
  roll: {type: sinusoid, ramp_s: 2.0, phase_deg: 90.0}
  pitch: {type: sinusoid, ramp_s: 2.0}

# Experiment IV (paper §3.4, Figs. 13-15): standing on the platform whose inclination changes in
# both planes, 5° about x and 8° about y (the amplitudes the paper's estimator reported). The
# paper gives no frequency; 0.1 Hz, faded in over 2 s, the axes a quarter period apart.
name: exp4
description: standing on the platform tilting 5 deg about x and 8 deg about y
duration_s: 30.0
platform:
  roll: {type: sinusoid, amplitude_deg: 5.0, frequency_hz: 0.1, ramp_s: 2.0}
  pitch: {type: sinusoid, amplitude_deg: 8.0, frequency_hz: 0.1, phase_deg: 90.0, ramp_s: 2.0}

# Experiment V (paper §3.5, Figs. 17a, 18a): walking in place while the platform pitches to −20°
# and back (the paper gives the range, not the rate: 20° over 6 s here); otherwise exp5.
base: exp5
name: exp5-sagittal
description: walking in place while the platform pitches to -20 deg
platform:
  pitch: {type: piecewise_linear, times_s: [0.0, 4.0, 10.0, 14.0, 20.0],
          angles_deg: [0.0, 0.0, -20.0, -20.0, 0.0]}

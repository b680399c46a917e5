# Experiment V (paper §3.5, Figs. 17b, 18b): walking in place while the platform rolls to −15°
# and back (the paper gives the range, not the rate: 15° over 6 s here); otherwise exp5.
base: exp5
name: exp5-lateral
description: walking in place while the platform rolls to -15 deg
platform:
  roll: {type: piecewise_linear, times_s: [0.0, 4.0, 10.0, 14.0, 20.0],
         angles_deg: [0.0, 0.0, -15.0, -15.0, 0.0]}

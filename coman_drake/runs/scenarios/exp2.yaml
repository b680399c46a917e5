# Experiment II (paper §3.2, Fig. 10): a hand pushes the robot's COM slowly forward and lets go;
# the COP is watched until it settles. The hand is a stiff spring moving the COM point 5 cm
# (the COM travels about 3.2 cm). The paper pushed its robot "until the COM was placed at
# approximately 0.1 m" (its equilibrium: 0.03 m), about 7 cm; with a 6 cm hand this model (the
# servo gains of the walking calibration) falls over its toes 1.5 s after the release
# without the stabiliser, so 5 cm is the largest push tried that neither falls from.
name: exp2
description: push the COM forward, hold, release
duration_s: 8.0
pushes:
- {start_s: 0.5, duration_s: 2.0, shape: ramp, rise_s: 1.5, hand_stiffness_N_per_m: 3000.0,
   hand_damping_Ns_per_m: 50.0, displacement_m: [0.05, 0.0, 0.0]}
analysis: {event_time_s: 2.5}

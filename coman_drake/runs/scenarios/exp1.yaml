# Experiment I (paper §3.1, Figs. 8-9): inclination estimation on flat ground while a hand pushes
# the robot, first forward (sagittal) then sideways (lateral), far enough that the feet tilt by
# more than 5° about their edges (under-actuation), and then impulsive pushes. With the contact
# logic the estimate must stay near the true 0°; the naive estimator (α_t = α_f) follows the feet.
name: exp1
description: estimation under pushes on flat ground
duration_s: 16.0
# the hand holds the robot with its COM beyond the toes for a while: not a fall
analysis: {com_outside_fall_s: 3.0}
pushes:
# sagittal: the hand moves the COM point forward and holds it there with the feet tilted
- {start_s: 1.0, duration_s: 4.0, shape: ramp, rise_s: 2.0, hand_stiffness_N_per_m: 1500.0,
   hand_damping_Ns_per_m: 300.0, displacement_m: [0.10, 0.0, 0.0]}
# lateral: to the left, the robot tilts about the outer edge of its left foot; the hand holds
# it there (grasp) and lets go gradually (in this model 0.16 m of one-sided push tilts the feet
# only 1.7° and 0.17 m already tips the robot over, so the lateral phase needs a holding hand)
- {start_s: 6.5, duration_s: 4.0, shape: ramp, rise_s: 2.0, fall_s: 2.0,
   hand_stiffness_N_per_m: 1500.0, hand_damping_Ns_per_m: 300.0, hand_grasp: true,
   displacement_m: [0.0, 0.23, 0.0]}
# impulsive pushes (0.2 s half sines), sagittal then lateral
- {start_s: 12.0, duration_s: 0.2, shape: half_sine, force_N: [60.0, 0.0, 0.0]}
- {start_s: 14.0, duration_s: 0.2, shape: half_sine, force_N: [0.0, 40.0, 0.0]}

# Experiment V (paper §3.5, Figs. 17b, 18b): walking in place while the platform rolls to −15°
# and back (the paper gives the range, not the rate: 15° over 6 s here). The pattern
# (coman_drake.gait; the paper's own, its ref. [10], is not given) sways the COM over the stance
# foot and lifts the other one; the admittance COM is superimposed on the pattern's COM, with the
# paper's walking gains (K_d 800 / 110 N·m/rad, B_d 400 / 80 N·m·s/rad about x / y) and a 2 Hz
# lateral cut-off of the inclination filter (§3.5). Baseline: --no-stabilizer.
name: exp5-lateral
description: walking in place while the platform rolls to -15 deg
duration_s: 29.0
# Pattern (ours; the paper does not give its own): 1 s steps, 30 % double support, 2 cm lifts,
# 4 cm sway. Picked from a small sweep (knee bend 0.6/0.8 rad, lift 2/3 cm, step 1.0/1.2 s, double
# support 30/40 %, sway 4/4.5 cm) as one on which the stabilised and the unstabilised robot both
# walk on flat ground; the first guess (0.8 s, 3 cm, 5.8 cm) tipped the model over within two
# steps, and 3 cm lifts fell with 1 s steps.
walking:
  enabled: true
  pattern: {step_time_s: 1.0, double_support_fraction: 0.3, lift_height_m: 0.02,
            sway_amplitude_m: 0.04, start_time_s: 1.0, start_ramp_s: 1.6, stop_ramp_s: 1.6,
            num_steps: 24}
# The pattern stops with one more step, from whose mid-swing the COM glides from over the stance
# foot to the centre (sway_stop: settle_step; ours, issue 16 F): with the former stop (fade) the
# body swung through the centre with both feet down and, on a turning plate, both soles rolled
# onto their edges and starved the estimator. Adopted by a rule written before the training
# family was run with it (README).
# Knees bent to 0.8 rad (standing: 0.4): with the straighter legs the COM IK cannot shift the COM
# more than ~4.5 cm sideways at its height with both soles flat; at 0.8 rad 9 cm is reachable.
# The pendulum length is that pose's COM height above Σ_B (0.3355 m), read from the model.
robot: {standing: {knee_rad: 0.8}}
# Walking-only settings of ours (README, "Walking in place"), not the paper's: the law's q̇0 goes
# through the same 5 Hz low-pass as its measured q̇ (the estimate steps when the support foot
# changes, and a raw q̇0 kicked θ_d by ~11° per 1°); the law acts fully in double support and with
# reduced authority on one foot (the identified K_s of eq. 5 is that of both feet: first 50 %,
# single_support_authority, from a sweep on these runs; since issue 16 N the per-axis values
# below, single_support_authority_xy, from the reduced model); eq. 19 averages only the feet
# whose α_t was refreshed since they touched down (controller.terrain.fresh_feet_only: a landing
# foot's α_t is one step old).
# The joint references follow the planned support (controller.sag_single_support) and Σ_B stays
# on the stance sole in single support (controller.stance_anchor), both on by default.
# The COM measurement the admittance law reads is low-passed at 3 Hz (controller.com_filter_hz;
# unfiltered, the stance foot's heel-to-toe rocking fed back through it: on a constant −12° slope
# the robot fell within its first step, with 10 Hz within three; with 3 Hz it walks on −20°).
# 3 Hz was chosen on issue 16's training family (README, P: against 2, 4.5 and 6 Hz, each
# with its matched equilibrium filter and its reduced-model one-foot authority, by a rule
# written before the runs; none lowered the training GRF ratio's median by 0.02).
# eq. 5 compares q0 with the measurement through the same 3 Hz low-pass
# (admittance.equilibrium_filter_hz = com_filter_hz; ours, issue 16): with q0 raw, the
# filter's lag behind the pattern's sway was read as a deviation and the law acted on it.
# The swing sole is commanded against the stance leg's measured deflection
# (controller.swing_levelling; ours, issue 16 E, in the baseline too): without it the swing sole
# pitched with the torso and landed heel first. Adopted by a rule written before the training
# family was run with it (README).
# While both feet carry load and eq. 18 holds a foot, that foot's roll is read from the line
# through both COPs, which lie in the plate (controller.terrain.double_support_roll_probe; ours,
# issue 16 I, in the baseline too): on a rolling plate both soles sit on a lateral edge and
# eq. 17 froze the roll. Adopted on the training family against its rule's baseline-torso item
# as written (7.16° against 7.1°; without the probe 7.14°, the bound's own reference): a
# judgement made after the run, within the scatter measured there, and said so in the README.
# Where the probe acts, a held foot whose COP is within the X band (on a lateral edge, whose
# line lies in the plate) also refreshes its pitch from its own sole
# (controller.terrain.double_support_edge_pitch; ours, issue 16 K, in the baseline too).
# Adopted by a rule written before the training family was run with it (every item met).
# The estimate is smoothed by a second-order tracking filter with the paper's cut-offs as its
# -3 dB points (controller.terrain.filter_type: tracking; ours, issue 16 L, in the baseline
# too): the first-order filter lagged a turning plate by 1/(2 pi f_c). Adopted by a rule written
# before the training family was run with it (every item met).
# On one foot the law acts with 20 % of its authority about x and 34 % about y
# (admittance.single_support_authority_xy; ours, issue 16 N, replacing the 50 % of
# single_support_authority on both axes): the authority that returns the walking law's one-foot
# loop to rest fastest on the reduced model (analysis.support_phases.SupportPhaseModes), with the
# one-foot stiffness and damping identified on the training baselines and the model's inertia.
# Adopted by a rule written before the training family was run with it (every item met).
# The waist command is turned against the IMU's measured pitch with a gain of 1.28
# (controller.torso_feedback_gain_xy; ours, issue 16 O, in the baseline too: it is part of
# the attitude compensation): half the gain at which the full loop about quiet standing goes
# unstable (2.56, a 7.75 Hz waist mode; analysis.torso_feedback), a gain margin of 2. The roll
# is left at 0 (within its limits everywhere). Adopted by a rule written before the training
# family was run with it (every item met).
controller:
  extensions: walking
  terrain: {cutoff_hz: [2.0, 5.0]}
  admittance: {desired_stiffness: [800.0, 110.0], desired_damping: [400.0, 80.0],
               discretization: measured, rate_filter_hz: 5.0, filter_equilibrium_rate: true}
platform:
  roll: {type: piecewise_linear, times_s: [0.0, 4.0, 10.0, 14.0, 20.0],
         angles_deg: [0.0, 0.0, -15.0, -15.0, 0.0]}

# Experiment III (paper §3.3, Figs. 11-12): a 5 kg mass on a 0.75 m pendulum strikes the front of
# the pelvis at 5° from the vertical and pushes the robot backwards; with the contact logic the
# estimate holds ~0 while the feet rotate about their heels, without it the robot adapts to a
# fictitious slope (positive feedback, Fig. 5). The paper releases the mass at 25° (1.15 m/s at
# impact); that impulse (5.75 N·s) knocks this 15.95 kg model over with or without the logic
# (its COM leaves at 0.30 m/s: the capture point lies ~6 cm beyond the heels), so the shipped
# scenario releases at 18° (0.81 m/s), the strongest impact that the stabilised model survives.
# The pendulum is caught just after the impact (0.45 s) and drawn back.
name: exp3
description: pendulum impact at the pelvis, 5 kg released at 18 deg (0.81 m/s)
duration_s: 6.0
pendulum: {enabled: true, release_deg: 18.0, impact_deg: 5.0, catch_s: 0.45}
# The estimate (and the raw foot inclination beside it) is judged from t = 0: the impact comes at
# ~0.36 s, and on the flat plate the estimate starts at the true 0° (no transient to wait for).
analysis: {event_time_s: 0.4, estimate_start_s: 0.0}

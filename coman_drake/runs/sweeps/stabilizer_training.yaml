# The training set on which the DCM stabiliser's two most influential gains were chosen (decision
# record "DCM stabiliser gains"): eight standing cases - two slopes about y, two about x, a push
# forward and one backward, each with a sideways component - for each candidate, a factor of two
# either side of the published HRP-4 values scaled to COMAN. Fixed before any candidate ran: the
# candidate with the fewest falls, then the smallest mean torso tilt maximum, wins.
name: stabilizer_training
base: stabilizer_training_base.yaml
controller: dcm
axes:
  platform.pitch.target_deg: [-7.0, 3.0]
  platform.roll.target_deg: [0.0, 4.0]
  pushes[0].force_N[0]: [-60.0, 60.0]
  controller.params.dcm_gain: [0.7, 1.41, 2.8]
  controller.params.cop_gain_rad_per_m_s: [[3.2, 3.2], [6.4, 6.4], [12.8, 12.8]]
repeats: 1

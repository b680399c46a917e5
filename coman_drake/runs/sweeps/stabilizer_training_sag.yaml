# The second step of the DCM stabiliser's training (decision record "DCM stabiliser gains"): the
# same eight cases with the gains the first step chose (by its rule), the shared sag offset off
# and on; the same rule decides.
extends: stabilizer_training.yaml
name: stabilizer_training_sag
axes:
  controller.params.dcm_gain: [1.41]
  controller.params.cop_gain_rad_per_m_s: [[6.4, 6.4]]
  controller.params.sag_compensation: [false, true]

# The controller's own gains about y (sagittal) on Exp. IV: the simulated envelope over the
# desired stiffness and damping, to set beside the linearised stability map of the same gains
# (coman-drake linearize, stability_maps_y.png).
name: gains_y
base: exp4
duration_s: 20.0
axes:
  controller.admittance.desired_stiffness[1]: {linspace: [30.0, 300.0, 5]}
  controller.admittance.desired_damping[1]: {linspace: [10.0, 150.0, 5]}
repeats: 1

# The controller's own gains about y (sagittal) on Exp. IV: the simulated envelope over the
# desired stiffness and damping, to set beside the linearised stability map of the same gains
# (coman-drake linearize, stability_maps_y.png).
name: gains_y
base: exp4
duration_s: 20.0
axes:
  controller.admittance.desired_stiffness[1]: {linspace: [30.0, 300.0, 5]}
  # 10-150 in five steps, then beyond: with the 2 Hz rate filter (the scenarios' default)
  # every point to 150 stands, and the full loop's linearisation grows from B_d^y = 300 on.
  controller.admittance.desired_damping[1]: [10.0, 45.0, 80.0, 115.0, 150.0, 225.0, 300.0, 400.0]
repeats: 1

version: 1
name: wrong_types
skeleton:
  preset: sagittal-14dof
  subject: {stature: tall, mass: 70 kg, sex: other}
phases:
  lift:
    duration: 1 s
    transcription: {bspline: {control_points: 2.5}}
    nodes: many
    costs: {name: torque_squared}

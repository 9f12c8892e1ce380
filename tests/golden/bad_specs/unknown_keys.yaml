version: 1
name: unknown_keys
skeleton:
  preset: sagittal-14dof
  subject: {stature: 1.75 m, mass: 70 kg, sex: male}
phase:
  lift:
    duration: 1 s
phases:
  lift:
    duration: 1 s
    transcription: {bspline: {control_points: 4, knots: 3}}
    node: 20

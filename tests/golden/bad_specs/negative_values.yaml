version: 1
name: negative_values
skeleton:
  preset: sagittal-14dof
  subject: {stature: 1.75 m, mass: -70 kg}
load:
  mass: -10 kg
  depth: 0.24 m
  width: 0.34 m
  height: 0 m
phases:
  lift:
    duration: -1.2 s
    transcription: {bspline: {control_points: 4}}
  carry:
    duration: {free: {lower: 2 s, upper: 1 s}}
    transcription: {bspline: {control_points: 6}}

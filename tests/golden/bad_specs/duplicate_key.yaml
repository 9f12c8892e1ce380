version: 1
name: duplicate_key
skeleton:
  preset: sagittal-14dof
  subject: {stature: 1.75 m, mass: 70 kg}
phases:
  lift:
    duration: 1 s
    duration: 2 s
    transcription: {bspline: {control_points: 4}}

version: 1
name: unknown_preset
skeleton:
  preset: sagittal-14-dof
  subject: {stature: 1.75 m, mass: 70 kg}
phases:
  lift:
    duration: 1 s
    transcription: {bspline: {control_points: 4}}

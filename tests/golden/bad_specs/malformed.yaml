name: malformed
skeleton:
  preset: sagittal-14dof
  subject: {stature: 1.75 m, mass: 70 kg
phases: {}

version: 1
name: references
skeleton:
  preset: sagittal-14dof
  subject: {stature: 1.75 m, mass: 70 kg}
load:
  mass: 10 kg
  depth: 0.24 m
  width: 0.34 m
  height: 0.26 m
  grip: {point: hand}
phases:
  lift:
    duration: 1 s
    transcription: {bspline: {control_points: 4}}
graph:
  edges:
    - {from: lift.end, to: carry.start}
    - {from: lift.middle, to: lift.start}
  timeline: [lift, unload]

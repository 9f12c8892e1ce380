version: 1
name: plugin_params
skeleton:
  preset: sagittal-14dof
  subject: {stature: 1.75 m, mass: 70 kg}
phases:
  lift:
    duration: 1 s
    transcription: {bspline: {control_points: 4}}
    costs:
      - name: torque_squared
        weight: 1
      - name: torque_squared
        params:
          joints: [lumbar, knee, hip_r]
          normalise: false
    constraints:
      - name: zmp_in_support
        params: {rear: heel_r}
      - name: posture
        params:
          at: middle
          values: {lumbar: 10 kg, pelvis_tz: 0.9 m}

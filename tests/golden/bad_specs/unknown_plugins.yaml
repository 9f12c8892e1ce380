version: 1
name: unknown_plugins
skeleton:
  preset: sagittal-14dof
  subject: {stature: 1.75 m, mass: 70 kg}
phases:
  lift:
    duration: 1 s
    transcription: {bspline: {control_points: 4}}
    costs:
      - name: torque_sqaured
    constraints:
      - name: joint_limit
      - name: zmp_in_support
        params: {rear: heel_r, front: toe_r}

# A small squat on the 40-DOF spatial model (paper 001's skeleton): the smallest standing task that goes
# through the whole 3D compile path (floating base, four contact bodies with polygon supports, 34 joint torques).
version: 1
name: squat_3d
description: >
  From upright standing to a 40-degree knee bend in 1 s, both feet flat on the floor, minimizing normalized
  joint torque squared, with the 40-DOF spatial model (preset spatial-40dof).

skeleton:
  preset: spatial-40dof
  subject: {stature: 175 cm, mass: 72 kg, sex: male}

phases:
  squat:
    duration: 1 s
    transcription:
      bspline: {control_points: 5}
    nodes: 9
    # Each rear foot and forefoot carries its own ground reaction (forces at the corners of its contact polygon).
    ground_contact: [rearfoot_r, forefoot_r, rearfoot_l, forefoot_l]
    costs:
      - name: torque_squared
    constraints:
      - name: joint_limits
      - name: torque_limits
      - name: foot_contact            # the feet stay where they stand (the heels' forward and lateral positions;
        params:                       # without y the feet slide apart)
          targets:
            - {point: heel_lateral_r, x: heel_lateral_r_x, y: heel_lateral_r_y}
            - {point: heel_medial_r, x: heel_medial_r_x, y: heel_medial_r_y}
            - {point: heel_lateral_l, x: heel_lateral_l_x, y: heel_lateral_l_y}
            - {point: heel_medial_l, x: heel_medial_l_x, y: heel_medial_l_y}
      - name: posture                 # quiet standing: the preset's reference pose, hip centre at its standing height
        params:                       # (every DOF given, so the initial guess needs no placement of free DOFs)
          at: start
          tolerance: 1 deg
          position_tolerance: 5 mm
          values:
            pelvis_tx: 0 m
            pelvis_ty: 0 m
            pelvis_tz: 0.530 stature
            pelvis_rotation: 0 deg
            pelvis_list: 0 deg
            pelvis_tilt: 0 deg
            lumbar_flexion: 0 deg
            lumbar_bending: 0 deg
            lumbar_rotation: 0 deg
            thoracic_flexion: 0 deg
            thoracic_bending: 0 deg
            thoracic_rotation: 0 deg
            shoulder_flexion_r: 0 deg
            shoulder_abduction_r: 0 deg
            shoulder_rotation_r: 0 deg
            elbow_flexion_r: 10 deg
            pronation_r: 0 deg
            wrist_flexion_r: 0 deg
            wrist_deviation_r: 0 deg
            hip_flexion_r: 0 deg
            hip_abduction_r: 0 deg
            hip_rotation_r: 0 deg
            knee_flexion_r: 0 deg
            ankle_dorsiflexion_r: 0 deg
            subtalar_inversion_r: 0 deg
            mtp_extension_r: 0 deg
            shoulder_flexion_l: 0 deg
            shoulder_abduction_l: 0 deg
            shoulder_rotation_l: 0 deg
            elbow_flexion_l: 10 deg
            pronation_l: 0 deg
            wrist_flexion_l: 0 deg
            wrist_deviation_l: 0 deg
            hip_flexion_l: 0 deg
            hip_abduction_l: 0 deg
            hip_rotation_l: 0 deg
            knee_flexion_l: 0 deg
            ankle_dorsiflexion_l: 0 deg
            subtalar_inversion_l: 0 deg
            mtp_extension_l: 0 deg
      - name: posture                 # knees bent 40 deg at the end, the rest free
        label: posture_end
        params:
          at: end
          tolerance: 2 deg
          values: {knee_flexion_r: 40 deg, knee_flexion_l: 40 deg}
      - name: rest
        params: {at: [start, end]}

solver:
  name: ipopt
  # IPOPT scales a row down only where its gradient exceeds nlp_scaling_max_gradient (default 100); the torque
  # rows' gradients reach ~450 here: with 10 the squat takes 40 iterations instead of 133 to the same optimum,
  # the 40-DOF probe built from this spec 86 instead of 508 (docs/performance.md, "The scaling as the route's
  # default?": not the route's default, as it moves the MOO lift's anchor and a maximum-weight optimum).
  options:
    tol: 1.0e-6
    max_iter: 300
    nlp_scaling_max_gradient: 10

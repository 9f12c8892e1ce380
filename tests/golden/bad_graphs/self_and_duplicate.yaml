# Lifting subtask of the 2D symmetric box delivery (paper 000, Section 4.1, eqs. 9-16, Table 1 "Lift/Unload").
# A 10.16 kg box is lifted from the floor to a comfortable waist height.
version: 1
name: lift_2d
description: >
  Floor-to-waist lift of a 10.16 kg box with the 14-DOF sagittal model, minimizing
  normalized joint torque squared (eq. 9) subject to eqs. 10-16.

skeleton:
  preset: sagittal-14dof
  subject:
    # Mean of the paper's 18 male participants (Section 3.1): 175.46 cm, 71.77 kg.
    stature: 175.46 cm
    mass: 71.77 kg
    sex: male

load:
  # Paper 000, Fig. 2c: 10.16 kg with the external load.  The box dimensions are not given in the
  # text; assumed equal to the box of paper 002 (0.34 x 0.24 x 0.26 m).
  name: box
  mass: 10.16 kg
  depth: 0.24 m     # antero-posterior
  width: 0.34 m     # medio-lateral
  height: 0.26 m
  grip:
    point: grip     # both hands (lumped) hold the box at its centre
    offset: [0 m, 0 m, 0 m]

phases:
  lift:
    description: From a squat-stoop at the box on the floor to upright standing holding it at waist height.
    # Lift duration: not given in the paper's text; 1.2 s assumed (typical self-paced floor-to-waist lifts).
    duration: 1.2 s
    # Table 2: 4 control points per DOF -> 14 x 4 = 56 design variables.
    transcription:
      bspline: {control_points: 4}
    nodes: 21
    # Both feet on the floor; in the symmetric sagittal model they coincide, so each carries half of
    # the ground reaction, applied at the zero-moment point (the paper's two-step inverse procedure).
    ground_contact: [hindfoot_r, forefoot_r, hindfoot_l, forefoot_l]
    # Table 2 of paper 000 for this subtask (SNOPT on an i5-1035G4 laptop).
    reference: {design_variables: 56, constraints: 217, cpu_time_s: 0.99, source: "paper 000, Table 2"}
    costs:
      - name: torque_squared          # eq. 9, sum over the 11 body joints (i = 4..n)
        weight: 1.0
    constraints:
      - name: joint_limits            # eq. 10
      - name: torque_limits           # eq. 11
      - name: foot_contact            # eq. 12: both feet flat, ankles at x = 0 (the paper's measured footprint)
        params:
          # Heel and ball positions of this skeleton standing with the ankles at x = 0:
          # heel 0.23 and ball 0.50 foot lengths behind/in front of the ankle (foot = 0.152 x stature).
          targets:
            - {point: heel_r, x: -0.0613 m}
            - {point: ball_r, x: 0.1334 m}
            - {point: heel_l, x: -0.0613 m}
            - {point: ball_l, x: 0.1334 m}
          tolerance: 2 mm
      - name: ground_clearance        # eq. 13: toes (and every other contact point) not below the floor
      - name: zmp_in_support          # eq. 14: both feet coincide in the sagittal plane
        params: {rear: heel_r, front: toe_r, margin: 1 cm}
      - name: box_body_clearance      # eq. 15: circles at hip, thigh, knee, shank, ankle, low/high spine
      - name: load_position           # the box starts on the floor: centre 0.40 m ahead of the ankles, 0.13 m up
        label: box_on_floor
        params: {at: start, x: 0.40 m, z: 0.13 m, tolerance: 1 cm}
      - name: load_position           # ... and ends at waist height
        label: box_at_waist
        params: {at: end, x: 0.35 m, z: 0.95 m, tolerance: 2 cm}
      - name: posture                 # eq. 16 at t = 0, epsilon = 10 deg
        # Start posture: not tabulated in the paper; computed by inverse kinematics of this skeleton for
        # the box centre 0.40 m in front of the ankles and 0.13 m high (box on the floor), feet flat,
        # knee flexion ~85 deg and ankle dorsiflexion ~25 deg (a squat-stoop).
        params:
          at: start
          tolerance: 10 deg
          values:
            pelvis_tilt: 43 deg
            lumbar: 35 deg
            shoulder: 78 deg
            elbow: 12 deg
            hip_r: 100 deg
            knee_r: 86 deg
            ankle_r: 26 deg
            mtp_r: 0 deg
            hip_l: 100 deg
            knee_l: 86 deg
            ankle_l: 26 deg
            mtp_l: 0 deg
      - name: posture                 # eq. 16 at t = T
        label: posture_end
        # End posture: upright, box centre 0.35 m in front of the ankles at 0.95 m (waist height),
        # again from inverse kinematics of this skeleton.
        params:
          at: end
          tolerance: 10 deg
          values:
            pelvis_tilt: 0 deg
            lumbar: 8 deg
            shoulder: 4 deg
            elbow: 67 deg
            hip_r: 2 deg
            knee_r: 4 deg
            ankle_r: 3 deg
            mtp_r: 0 deg
            hip_l: 2 deg
            knee_l: 4 deg
            ankle_l: 3 deg
            mtp_l: 0 deg

  hold:
    duration: 0.5 s
    transcription: {bspline: {control_points: 4}}
    nodes: 5
    ground_contact: [hindfoot_r, forefoot_r, hindfoot_l, forefoot_l]
    costs: [{name: torque_squared}]

graph:
  edges:
    - {from: lift.end, to: lift.end}
    - {from: lift.end, to: hold.start}
    - {from: lift.start, to: hold.start}
solver:
  name: ipopt
  options:
    tol: 1.0e-6
    max_iter: 500

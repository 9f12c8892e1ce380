# Maximum-weight symmetric lift from the floor to 1 m on the 40-DOF spatial model (paper 001): the box weight W
# and the lift time T are design variables; minimize 0.15 N[effort] - 0.85 N[log(W + 10)] (eq. 9) subject to
# the constraints of the paper's Sections 2.3-2.4 (docs/max_lift.md, "3D": each equation, its term and every
# deviation).
version: 1
name: max_lift_3d
description: >
  The heaviest box (65 x 35 x 15 cm) a male subject of strength percentile z = 1.05 lifts symmetrically from
  the floor to 1 m, held between both hands, and how fast, with the 40-DOF spatial model (paper 001): box
  weight and lift duration free, weighted sum of effort and -log(W + 10), subject to joint ranges and
  strengths, both feet flat, the box clear of the body, square between the hands and level.

skeleton:
  preset: spatial-40dof
  subject:
    # Paper 001's participant is "a healthy young male adult" (no stature or mass in the text): the mean male
    # participant of paper 000 (175.46 cm, 71.77 kg), as specs/max_lift_2d.yaml.
    stature: 175.46 cm
    mass: 71.77 kg
    sex: male
    strength_z: 1.05   # paper 001, Section 4

quantities:
  box_floor_x: toe_x + 0.5 load_depth + 5 cm   # on the floor, 5 cm in front of the toe tips
  box_floor_z: 0.5 load_height
  box_top_x: 0.5 load_depth + 0.13 stature     # at 1 m, in front of the chest (clear of the body's spheres)
  box_top_z: 1.0 m                             # "up to 1 meter height" (Section 3): the box centre at 1 m

load:
  # Section 3: a 65 x 35 x 15 cm box.  Held from the sides, the 65 cm between the hands (eq. 15: wrist
  # distance = box width), 35 cm deep, 15 cm high.
  name: box
  mass: {free: {lower: 5 kg, upper: 60 kg, initial: 15 kg}}
  depth: 0.35 m
  width: 0.65 m
  height: 0.15 m
  grip:
    point: [grip_r, grip_l]   # between both hands, each carrying half (the paper's 2 N load split, exactly)

phases:
  lift:
    description: From a squat at the box on the floor to upright standing holding it at 1 m.
    duration: {free: {lower: 0.6 s, upper: 3 s, initial: 1.3 s}}
    transcription:
      bspline: {control_points: 7}
    nodes: 13
    ground_contact: [rearfoot_r, forefoot_r, rearfoot_l, forefoot_l]
    costs:
      - name: effort                  # eq. 9, first term: (tau_i / (tau_i^U - tau_i^L))^2 integrated
        params:
          normalize_by: dynamic_range
      - name: log_weight              # eq. 9, second term: -log(W + 10), W in N
        params: {offset: 10}
    objective:
      weighted_sum:
        terms: {effort: 0.15, log_weight: 0.85}   # w1 = 0.15, w2 = 0.85
        normalize: initial_guess
    constraints:
      - name: joint_limits            # eq. 10
      - name: dynamic_strength        # eq. 11: each joint's strength as a function of its angle and speed
                                      # (Anderson et al. 2007, Millard et al.) at the subject's strength_z
      - name: torque_limits           # the DOFs no strength data covers (abduction, rotation, trunk bending and
        params:                       # rotation, subtalar, toes): their static capacities (docs/presets.md)
          joints: [shoulder_abduction_r, shoulder_abduction_l, hip_abduction_r, hip_abduction_l, hip_rotation_r,
                   hip_rotation_l, lumbar_bending, lumbar_rotation, thoracic_bending, thoracic_rotation,
                   subtalar_inversion_r, subtalar_inversion_l, mtp_extension_r, mtp_extension_l]
      - name: symmetry                # Section 2.3 (9): the lift is symmetric
      - name: foot_contact            # eq. 12: both feet flat where they stand (the heels held forward and
                                      # laterally: with x alone both feet slid 7 cm apart, foot_slip 13 cm/s)
        params:
          targets:
            - {point: heel_lateral_r, x: heel_lateral_r_x, y: heel_lateral_r_y}
            - {point: heel_medial_r, x: heel_medial_r_x, y: heel_medial_r_y}
            - {point: heel_lateral_l, x: heel_lateral_l_x, y: heel_lateral_l_y}
            - {point: heel_medial_l, x: heel_medial_l_x, y: heel_medial_l_y}
          tolerance: 5 mm             # 2 mm (as specs/max_lift_2d.yaml) ends locally infeasible at z = 0
      - name: ground_clearance        # no contact point below the floor
      - name: box_body_clearance      # eq. 14: the box clear of the body's spheres
      - name: grasp                   # eqs. 15-16: the hands the box's width apart, level (and square)
      - name: load_position           # eq. 17: the box on the floor at t = 0 ...
        label: box_on_floor
        params: {at: start, x: box_floor_x, z: box_floor_z, tolerance: 1 cm}
      - name: load_position           # ... and at 1 m at t = T
        label: box_at_top
        params: {at: end, x: box_top_x, z: box_top_z, tolerance: 2 cm}
      - name: posture                 # eq. 19 at t = 0 (+-10 deg): by inverse kinematics of the task
        params:
          at: start
          tolerance: 10 deg
          ik: {x: box_floor_x, z: box_floor_z, reference: squat}
      - name: posture                 # eq. 19 at t = T
        label: posture_end
        params:
          at: end
          tolerance: 10 deg
          ik: {x: box_top_x, z: box_top_z, reference: stand_holding}
      - name: rest                    # eq. 18, and leaving/reaching rest smoothly
        params: {at: [start, end], accelerations: true}
      - name: grf_window              # eq. 20 at t = 0 and T: each foot half the vertical force +- 40 N
        label: grf_right
        params:
          bodies: [rearfoot_r, forefoot_r]
          targets: [{at: start, share: 0.5}, {at: end, share: 0.5}]
      - name: grf_window
        label: grf_left
        params:
          bodies: [rearfoot_l, forefoot_l]
          targets: [{at: start, share: 0.5}, {at: end, share: 0.5}]

solver:
  name: ipopt
  options:
    tol: 1.0e-6
    max_iter: 1000

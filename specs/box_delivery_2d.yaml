# The complete 2D symmetric box delivery of paper 000 (Sections 3.2 and 4, Figure 3, Tables 1 and 2):
# lift a 10.16 kg box from the floor, carry it five steps (an initial transition step with the left leg,
# three carrying steps, a final transition step) and set it on a 0.5 m table.
#
# Given data not in the paper's text are assumptions, marked "assumed" below:
#   step length 0.2736 x stature = 0.48 m for the paper's subject (five steps over "about 2.4 m": the feet end
#                        4 x 0.48 = 1.92 m ahead, the box travels about 2.1 m from the floor to the table)
#   step time 0.50 s    (0.96 m/s, a typical loaded walking speed); other subjects at the same Froude number
#   double support 10 % of a carrying step (25 % in the transitions), mid-swing at 60 % of the step
#   (knee flexion, eq. 17: 60 +- 10 deg)
#   carrying posture: the upper body at the lift's end posture (lumbar 8, shoulder 5, elbow 67 deg)
#   boundary postures (lift start/end, unload start/end): inverse kinematics of this subject for the box
#         and foot targets below (posture 'ik'), nearest to the preset's reference postures, box clear
#         of the body, static COM of body + box 2 cm inside the foot
#   feet: the landmarks heel_x, ball_x (0.23 and 0.50 foot lengths behind/in front of the ankle, foot =
#         0.152 x stature; with this subject heel -0.0613 m, ball +0.1334 m, toe tip +0.2054 m)
version: 1
name: box_delivery_2d
description: Lift, transition step, three carrying steps, transition step, unload (paper 000, Figure 3).

skeleton:
  preset: sagittal-14dof
  subject: {stature: 175.46 cm, mass: 71.77 kg, sex: male}   # paper 000, Section 3.1

# The task relative to the subject (docs/subjects.md); values for 175.46 cm in comments.
# The table is where it is (world coordinates); the box on the floor, the waist and the steps follow the subject.
quantities:
  step: 0.2736 stature                            # assumed step length (0.48 m)
  # The gait's times scale with the square root of stature (dynamic similarity: every subject walks at the
  # paper's subject's Froude number v^2 / (g h)): with the segments' lengths and masses scaled by stature and
  # body mass, inertial torques then grow as m h, as gravity's and the strength (m h) do, at any stature
  # (docs/subjects.md, "The gait's times and the toes").  Fixed times (0.5 s per step until 2026-12-20) left
  # a 190 cm subject's ankles 8 % more inertial torque per strength than the paper's subject's: neither
  # 190 cm subject converged.
  gait_time_scale: (stature / (1.7546 m))**0.5
  step_time: 0.5 s * gait_time_scale              # assumed for the paper's subject (0.50 s)
  walking_speed: step / step_time                 # (0.96 m/s)
  box_floor_x: toe_x + 0.5 load_depth + 7.5 cm    # 7.5 cm in front of the toe tips (0.40 m)
  box_floor_z: 0.5 load_height                    # on the floor (0.13 m)
  box_waist_x: 0.1995 stature                     # (0.35 m)
  box_waist_z: 0.5414 stature                     # waist height, 2 cm above the hip-joint centres (0.95 m)
  table_top: 0.5 m
  table_edge_x: 0.36 m
  box_table_x: 0.50 m                             # 2 cm past the table's edge
  box_table_z: table_top + 0.5 load_height        # resting on it (0.63 m)

load:
  name: box
  mass: 10.16 kg          # paper 000, Fig. 2c
  depth: 0.24 m           # assumed (box of paper 002)
  width: 0.34 m
  height: 0.26 m
  grip: {point: grip, orientation: level}

phases:
  # ------------------------------------------------------------------------------------------ lift
  lift:
    description: Squat-stoop at the box on the floor to upright holding it at waist height (Section 4.1).
    duration: 1.2 s       # assumed
    transcription: {bspline: {control_points: 4}}        # Table 2: 4 control points per DOF
    nodes: 21
    ground_contact: [hindfoot_r, forefoot_r, hindfoot_l, forefoot_l]   # both feet flat: heel-ball and ball-toe
    reference: {design_variables: 56, control_points: 4, constraints: 217, cpu_time_s: 0.99, source: "paper 000, Table 2"}
    costs:
      - {name: torque_squared}                            # eq. 9
    constraints:
      - {name: joint_limits}                              # eq. 10
      - {name: torque_limits}                             # eq. 11
      - name: foot_contact                                # eq. 12
        params:
          targets:
            - {point: heel_r, x: heel_x}
            - {point: ball_r, x: ball_x}
            - {point: heel_l, x: heel_x}
            - {point: ball_l, x: ball_x}
      - {name: ground_clearance}                          # eq. 13
      - {name: zmp_in_support, params: {rear: heel_r, front: toe_r, margin: 1 cm}}   # eq. 14
      - {name: box_body_clearance}                        # eq. 15
      - name: load_position
        label: box_on_floor
        params: {at: start, x: box_floor_x, z: box_floor_z}
      - name: load_position
        label: box_at_waist
        params: {at: end, x: box_waist_x, z: box_waist_z, tolerance: 2 cm}
      - name: posture                                     # eq. 16: inverse kinematics of the task for this
        params:                                           # subject (docs/lift.md, "Postures from the task")
          at: start
          ik: {x: box_floor_x, z: box_floor_z, reference: squat}
      - name: posture
        label: posture_end
        params:
          at: end
          ik: {x: box_waist_x, z: box_waist_z, reference: stand_holding}
      - {name: rest, params: {at: [start]}}               # the box rests on the floor at the grip

  # ---------------------------------------------------------------------------------- transition 1
  transition_1:
    description: From standing to the carrying gait - the left foot steps one step forward (Section 4.3).
    # assumed: 0.8 s for the paper's subject - starting from the feet together, the body needs about that long to
    # reach walking speed with the ZMP under the stance foot (inverted-pendulum estimate; 0.6 s is infeasible);
    # an inverted pendulum's times scale with the square root of its length, as the steps' do (gait_time_scale)
    duration: 0.8 s * gait_time_scale
    # Table 2 uses 6 control points; with q and q-dot fixed at both ends (eq. 23) that leaves 2 free
    # control points per DOF, too few for the stance foot, push-off, swing and landing constraints at all
    # 21 nodes (measured: locally infeasible with 6 and 8; with 10 optimal for 155-175 cm but not for
    # 190 cm subjects; 12 for all of 155-190 cm). See docs/delivery.md and docs/subjects.md.
    transcription: {bspline: {control_points: 12}}
    nodes: 21
    # when each part of each foot may press on the floor (the optimizer finds how hard): the right foot flat until
    # its heel rises at s = 0.8, then on its forefoot; the left heel rises at once, its ball pushes off until
    # s = 0.25, and the foot lands flat at s = 0.9 (the carry starts in double support)
    ground_contact:
      margin: 1 cm                                        # eq. 14's margin, for each foot
      # the whole reaction inside the right forefoot between the nodes too, in its single support before the
      # left foot lands (without: 1.2 cm past the toes for a 190 cm subject; docs/delivery.md), and the forces
      # within 0.95 mu at the nodes and midpoints (without: |Fx|/Fz = 0.512 between them, 190 cm)
      between_nodes: true
      friction_margin: 0.05
      no_slip: 1 cm/s                                     # loaded soles do not slide (docs/delivery.md, "Feet that
      bodies:                                             # do not slide"); without: toe_l 10.5 cm/s at t = 0.78 s
        hindfoot_r: [0, 0.8]
        forefoot_r: always
        hindfoot_l: [[0, 0.1], [0.9, 1]]
        forefoot_l: [[0, 0.25], [0.9, 1]]
    reference: {design_variables: 86, control_points: 6, constraints: 526, cpu_time_s: 0.62, source: "paper 000, Table 2"}
    objective: {normalize: initial_guess}                 # c_e, c_d of eq. 22: both terms start at 1
    costs:
      - {name: torque_squared, weight: 1.0}               # eq. 22, first term
      - {name: discomfort, weight: 1.0}                   # eq. 22, second term
    constraints:
      - {name: joint_limits}
      # between the nodes too (midpoints and knots), within 90 % of the strength there: the right ankle's torque
      # changes by 30 N m in 10 ms in single support, and peaked at 105 % (rows at 100 %), 102 % (95 %) between
      # the rows (docs/delivery.md, "Joint torques between the nodes")
      - {name: torque_limits, params: {between_nodes: true, fraction: 0.9}}
      # the right foot stands flat, then rolls onto its ball before the carrying step starts (s = 0.8);
      # the left foot pushes off on its ball, swings, and lands flat one step ahead
      - name: foot_contact
        label: stance_right
        params:
          targets: [{point: heel_r, x: heel_x}, {point: ball_r, x: ball_x}]
          during: [0, 0.8]
      - name: foot_contact
        label: right_heel_off
        params: {targets: [{point: ball_r, x: ball_x}], during: [0.8, 1]}
      - name: foot_contact
        label: left_push_off
        params: {targets: [{point: ball_l, x: ball_x}], during: [0, 0.25]}
      - name: foot_contact                                # lands flat at s = 0.9: double support into the carry
        label: left_landing
        params:
          targets: [{point: heel_l, x: heel_x + step}, {point: ball_l, x: ball_x + step}]
          during: [0.9, 1]
      - {name: ground_clearance}
      # eq. 14 (ZMP in the support) follows from ground_contact here: each foot's centre of pressure stays in
      # that foot, and the ZMP is their force-weighted mean
      - {name: box_body_clearance}
      - {name: knee_flexion, params: {joint: knee_l, at: 0.58}}     # eq. 17, mid-swing of the left leg

  # ---------------------------------------------------------------------------------------- carry
  carry:
    description: One carrying step (the right leg swings); repeated mirrored for the following steps (Section 4.2).
    duration: step_time   # assumed
    # Table 2 uses 6; with the loaded feet held still (ground_contact's no_slip) 6 cannot lift the pushing-off
    # right forefoot from rest at s = 0.1 and still flex the knee for the swing (locally infeasible: docs/delivery.md)
    transcription: {bspline: {control_points: 8}}
    nodes: 21
    # the trailing right forefoot pushes off in double support (s <= 0.1) and the right foot lands flat at s = 1;
    # the left foot is flat until heel-off (s = 0.6), then on its forefoot
    ground_contact:
      margin: 1 cm
      # the whole reaction inside the left forefoot between the nodes too, before the right heel strikes
      # (without: 0.8 cm past the toes at t = 0.49 s; docs/delivery.md)
      between_nodes: true
      no_slip: 1 cm/s                                     # without: ball_r 12 cm/s at t = 0.04 s
      bodies:
        hindfoot_r: [1, 1]
        forefoot_r: [[0, 0.1], [1, 1]]
        hindfoot_l: [0, 0.6]
        forefoot_l: always
    reference: {design_variables: 86, control_points: 6, constraints: 783, cpu_time_s: 2.39, source: "paper 000, Table 2"}
    costs:
      - {name: torque_squared}                            # eq. 9 over the step
    constraints:
      - {name: joint_limits}                              # eq. 10
      # eq. 11, not in the paper's carry (without it: knee_l 152 %, hip_l 148 % of their strength), between the
      # nodes too and within 95 % of the strength at the rows (with 100 %: ankle_l 101 % between them)
      - {name: torque_limits, params: {between_nodes: true, fraction: 0.95}}
      # Contact schedule, consistent with the mirrored repeat: at the left heel strike (s = 0) the right foot
      # is already on its ball; it pushes off, swings and lands flat one step ahead (s = 1), while the left
      # foot is flat until heel-off (s = 0.6) and then rolls over its ball.
      - name: foot_contact
        label: stance_left
        params:
          targets: [{point: heel_l, x: heel_x}, {point: ball_l, x: ball_x}]
          during: [0, 0.6]
      - name: foot_contact
        label: left_heel_off
        params: {targets: [{point: ball_l, x: ball_x}], during: [0.6, 1]}
      - name: foot_contact
        label: right_push_off
        params: {targets: [{point: ball_r, x: ball_x - step}], during: [0, 0.1]}
      - name: foot_contact
        label: right_landing
        params:
          targets: [{point: heel_r, x: heel_x + step}, {point: ball_r, x: ball_x + step}]
          during: [1, 1]
      - {name: ground_clearance}                          # eq. 13; eq. 14 follows from ground_contact
      - {name: box_body_clearance}                        # eq. 15
      - {name: knee_flexion, params: {joint: knee_r, at: 0.6}}      # eq. 17
      - name: knee_flexion                                # the stance knee yields in loading response, peaking
        label: loading_response                           # at ~15 % of the gait cycle (30 % of this step) at
        params: {joint: knee_l, at: 0.3, angle: 15 deg, tolerance: 5 deg}   # 15-20 deg (docs/delivery.md)
      - name: tracking                                    # eq. 18: upper body at the carrying posture
        params: {values: {lumbar: 8 deg, shoulder: 5 deg, elbow: 67 deg}}
      - name: angle_limits                                # trunk and pelvis near upright, as in normal gait
        label: upright                                    # (docs/delivery.md, "Sanity check against gait")
        params: {limits: {trunk_pitch: [-10 deg, 10 deg], pelvis_pitch: [-10 deg, 10 deg]}}
      - name: tracking                                    # the measured walking speed (assumed 0.96 m/s) +- 25 %
        label: walking_speed
        params: {values: {pelvis_tx: walking_speed}, tolerance: 0.25 walking_speed, quantity: qd}

  # --------------------------------------------------------------------------------- transition 2
  transition_2:
    description: From the carrying gait to standing - the left foot steps beside the right (Section 4.3).
    duration: 0.6 s * gait_time_scale    # assumed (0.6 s for the paper's subject)
    transcription: {bspline: {control_points: 12}}       # as transition_1 (Table 2: 6)
    nodes: 21
    # the right foot, just landed, stands flat; the left forefoot pushes off until s = 0.25, the foot lands flat
    ground_contact:
      margin: 1 cm
      between_nodes: true                                 # without: 1-1.6 cm past the right toes (t = 0.32 s)
      friction_margin: 0.05                               # as transition_1
      no_slip: 1 cm/s                                     # without: toe_r 8.2 cm/s at t = 0 (the landed foot)
      bodies:
        hindfoot_r: always
        forefoot_r: always
        hindfoot_l: [1, 1]
        forefoot_l: [[0, 0.25], [1, 1]]
    reference: {design_variables: 86, control_points: 6, constraints: 526, cpu_time_s: 0.79, source: "paper 000, Table 2"}
    objective: {normalize: initial_guess}
    costs:
      - {name: torque_squared, weight: 1.0}
      - {name: discomfort, weight: 1.0}
    constraints:
      - {name: joint_limits}
      # between the nodes too, within 95 % of the strength at the rows (with 100 %: ankle_r 103 %, knee_r 102 %
      # between them; docs/delivery.md)
      - {name: torque_limits, params: {between_nodes: true, fraction: 0.95}}
      - name: foot_contact                                # right foot, just landed, flat at x = 0
        label: stance_right
        params:
          targets: [{point: heel_r, x: heel_x}, {point: ball_r, x: ball_x}]
      - name: foot_contact                                # left foot pushes off one step behind...
        label: left_push_off
        params: {targets: [{point: ball_l, x: ball_x - step}], during: [0, 0.25]}
      - name: foot_contact                                # ...and lands beside the right
        label: left_landing
        params:
          targets: [{point: heel_l, x: heel_x}, {point: ball_l, x: ball_x}]
          during: [1, 1]
      - {name: ground_clearance}                          # eq. 14 follows from ground_contact
      - {name: box_body_clearance}
      - {name: knee_flexion, params: {joint: knee_l, at: 0.62}}

  # ----------------------------------------------------------------------------------------- unload
  unload:
    description: From standing with the box at waist height to setting it on the 0.5 m table (Section 4.1).
    duration: 1.2 s       # assumed
    transcription: {bspline: {control_points: 4}}
    nodes: 21
    ground_contact: [hindfoot_r, forefoot_r, hindfoot_l, forefoot_l]
    reference: {design_variables: 56, control_points: 4, constraints: 217, cpu_time_s: 1.92, source: "paper 000, Table 2"}
    costs:
      - {name: torque_squared}
    constraints:
      - {name: joint_limits}
      - {name: torque_limits}
      - name: foot_contact
        params:
          targets:
            - {point: heel_r, x: heel_x}
            - {point: ball_r, x: ball_x}
            - {point: heel_l, x: heel_x}
            - {point: ball_l, x: ball_x}
      - {name: ground_clearance}
      - {name: zmp_in_support, params: {rear: heel_r, front: toe_r, margin: 1 cm}}
      - {name: box_body_clearance}
      - name: load_position
        label: box_at_waist
        params: {at: start, x: box_waist_x, z: box_waist_z, tolerance: 2 cm}
      - name: load_position                               # on the table: bottom at 0.5 m, 2 cm past its edge
        label: box_on_table
        params: {at: end, x: box_table_x, z: box_table_z, tolerance: 5 mm}
      - {name: box_table_clearance, params: {edge_x: table_edge_x, top_z: table_top}}
      - name: posture                                     # eq. 16: standing, as at the end of the lift
        params:
          at: start
          ik: {x: box_waist_x, z: box_waist_z, reference: stand_holding}
      - name: posture                                     # inverse kinematics for the box on the table
        label: posture_end
        params:
          at: end
          ik: {x: box_table_x, z: box_table_z, reference: semi_squat}
      - {name: rest, params: {at: [end]}}                 # the box comes to rest on the table

graph:
  edges:
    - {from: lift.end, to: transition_1.start}                        # eq. 23, same floor frame
    - {from: carry.start, to: transition_1.end, shift: [pelvis_tx]}  # the carry is solved in its own frame
    - {from: carry.end, to: transition_2.start, shift: [pelvis_tx]}
    - {from: unload.start, to: transition_2.end, shift: [pelvis_tx]}
  timeline:
    - lift
    - transition_1
    - {phase: carry, repeat: 3, mirror: true}      # eqs. 19-21: each step is the previous one mirrored
    - transition_2
    - unload

solve: {strategy: auto}       # here simultaneous: q, q-dot, q-ddot and the feet's forces continuous at seams
solver:
  name: ipopt
  # IPOPT scales down every row whose largest gradient entry at the initial guess exceeds 10 (its default: 100):
  # the torque and balance rows' gradients are 1e2-1e4 against ~1 for the positions'.  With 100 the one NLP
  # crawled ~400 iterations with steps cut to 1e-4..1e-2 by the fraction-to-the-boundary rule; with 10 and the
  # first barrier parameter 0.01 (the route's default: 0.001) it reaches the same optimum in 87 iterations
  # instead of 431, 178 instead of 642 for a 155 cm subject (docs/performance.md, "Fewer iterations").
  # Not defaults of the route: on the multi-objective lift the scaling changes the anchors.
  # max_iter 1500: with the gait's times at equal Froude numbers a 155 cm female subject is optimal after 1112
  # iterations (docs/subjects.md, "The gait's times and the toes").
  options: {max_iter: 1500, nlp_scaling_max_gradient: 10, mu_init: 0.01}

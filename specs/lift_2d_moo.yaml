# Floor-to-shelf lift with a weighted sum of physical effort and load-motion smoothness
# (paper 002, Sections 2-4, eqs. 2-15, Table 2), on the five-link sagittal model.
version: 1
name: lift_2d_moo
description: >
  A younger male lifts a box from the floor 40 cm in front of his ankles to a shelf 58 cm away at elbow
  height, load 15 % of his maximum lifting capacity; objective w_E N(effort) + w_S N(load jerk).

skeleton:
  preset: sagittal-5link
  subject:
    # paper 002, Table 1, younger males: 171.5 cm, 57.3 kg; maximum lifting capacity 32.9 kg
    stature: 171.5 cm
    mass: 57.3 kg
    sex: male

load:
  name: box
  mass: 4.935 kg           # 15 % of 32.9 kg
  depth: 0.24 m            # the paper's box: 0.34 x 0.24 x 0.26 m (width x depth x height)
  width: 0.34 m
  height: 0.26 m
  grip: {point: grip, orientation: level}

objective:
  weighted_sum:
    terms: {effort: 0.9, load_jerk: 0.1}    # the paper's optimum for younger adults (w_E = 0.9, w_S = 0.1)
    normalize: anchor                       # eq. 6

phases:
  lift:
    description: Floor to shelf at elbow height, feet fixed.
    duration: 1.5 s          # assumed: the paper takes T from each measured trial
    transcription:
      hermite7: {points: [0.2, 0.4, 0.6, 0.8], fixed_ends: true}   # eq. 14: 4 x 5 = 20 design variables
    nodes: 31
    costs:
      - name: effort         # eq. 3. Strengths S_i (N m): Millard's peak isometric torques scaled to this subject
                             # (mass x stature), both arms / both legs, in the direction that lifts (ankle
                             # plantarflexion, knee and hip extension, shoulder and elbow flexion). The paper's
                             # Chaffin et al. (2006) 50th-percentile static strengths are not in the shared data.
        params:
          strengths: {ankle: 208.4, knee: 465.7, hip: 286.6, shoulder: 148.6, elbow: 165.3}
      - name: load_jerk      # eq. 4
    constraints:
      - name: posture        # start: stoop at the box (inverse kinematics of this model with Table 2's limits and
        params:              # the body+box COM over the feet: the hands reach the box centre 0.39 m ahead and
                             # 0.18 m up, 5 cm above a box on the floor; the paper uses the measured posture)
          at: start
          tolerance: 0 deg
          values: {ankle: 9.8 deg, knee: 2 deg, hip: -111 deg, shoulder: 103.2 deg, elbow: 2.9 deg}
      - name: posture        # end: the box over the shelf (58 cm away, at elbow height 1.084 m): its centre at
        label: posture_end   # 0.70 m (fully over the shelf) and 1.26 m (5 cm above it, like the start)
        params:
          at: end
          tolerance: 0 deg
          values: {ankle: 3.1 deg, knee: 2 deg, hip: -20.6 deg, shoulder: 91.1 deg, elbow: 6.8 deg}
      - name: angle_limits   # eq. 7, Table 2 (Chaffin et al. 2006), included angles as published
        params:
          limits:
            alpha_elbow: [38 deg, 180 deg]
            alpha_shoulder: [-61 deg, 188 deg]
            alpha_hip: [67 deg, 180 deg]
            alpha_knee: [67 deg, 180 deg]
            alpha_ankle: [55 deg, 128 deg]
      - name: strength_limits          # eq. 10, with the same strengths as the effort term
        params:
          strengths: {ankle: 208.4, knee: 465.7, hip: 286.6, shoulder: 148.6, elbow: 165.3}
      - name: com_in_support           # eq. 11: heel to 5th metatarsal (0.23 and 0.50 foot lengths from the ankle)
        params: {heel_x: -0.060 m, toe_x: 0.130 m}
      - name: box_segment_clearance    # eq. 12: trunk rectangle, thigh and shank cylinders (assumed widths)
        params:
          segments:
            - {body: trunk, start: [0, 0, 0], end: [0, 0, 0.494], width: 0.20 m}        # ASIS-PSIS
            - {body: thigh, start: [0, 0, 0], end: [0, 0, 0.420], width: 0.10 m}        # femoral epicondyles
            - {body: shank, start: [0, 0, 0], end: [0, 0, 0.422], width: 0.10 m}
      - name: load_clearance           # eq. 13: a circle tangent under the shelf, its centre one radius behind the
        # shelf edge (58 cm, 1.084 m). Paper: diameter = box height (0.26 m); with it the fixed-end Hermite
        # trajectory of this model cannot pass around the circle (locally infeasible, measured), so 0.13 m.
        params: {x: 0.645 m, z: 1.0195 m, diameter: 0.13 m}
      # eq. 9 (data-based velocity corridors) needs the paper's database of measured lifts, which is not
      # available here; fit one with 'motionspec corridors fit' and add:
      #   - name: velocity_corridor
      #     params: {file: corridors.csv, predictors: {W: 15, H: 63.2, A: 0}}

solver:
  name: ipopt

sweep:                      # 'motionspec sweep specs/lift_2d_moo.yaml -o OUT': the 11 weight pairs of Figure 4
  set: {objective.weighted_sum.terms.effort: "0:0.1:1"}
  couple: {load_jerk: 1-effort}

version: 1
name: limits_reversed
skeleton:
  tree:
    bodies:
      - {name: thigh, mass: 7 kg, com: [0, 0, -0.18], inertia: {ixx: 0.1, iyy: 0.1, izz: 0.02}}
      - {name: shank, mass: 3 kg, com: [0, 0, -0.2], inertia: {ixx: 0.04, iyy: 0.04, izz: 0.005}}
    joints:
      - {name: hip, type: revolute, parent: world, child: thigh, axis: [0, 1, 0], limits: [120 deg, -30 deg]}
      - {name: knee, type: revolute, parent: thigh, child: shank, origin: {xyz: [0, 0, -0.42]}, axis: [0, 1, 0]}
phases:
  swing:
    duration: 0.5 s
    transcription: {bspline: {control_points: 5}}
    constraints:
      - name: joint_limits
        params:
          override: {knee: [150 deg, 0 deg]}

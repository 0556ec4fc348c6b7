# CrowdNav's circle crossing with a mixed crowd: each human ORCA (50%), social force (30%) or straight-line
# (20%), drawn per episode; the robot is visible and each human sees it with probability 0.5.
defaults:
  - circle_crossing
  - _self_
condition: mixed
robot_visible: true
humans:
  model: mixture
  mixture: {orca: 0.5, sfm: 0.3, linear: 0.2, static: 0.0, hsfm: 0.0}
  reactivity: 0.5

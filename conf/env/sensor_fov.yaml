# CrowdNav's circle crossing seen through a 120 deg field of view, centred on the robot's direction of motion.
defaults:
  - circle_crossing
  - _self_
condition: fov
sensor:
  fov: 2.0943951023931953

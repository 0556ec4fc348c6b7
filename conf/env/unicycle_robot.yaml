# CrowdNav's circle crossing with a unicycle robot: turn within pi/3, then drive (sgnav.sim.drive).
defaults:
  - circle_crossing
  - _self_
robot:
  kinematics: unicycle

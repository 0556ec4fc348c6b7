# CrowdNav's circle crossing with a differential-drive robot: two wheel speeds 0.7 m apart (sgnav.sim.drive).
defaults:
  - circle_crossing
  - _self_
robot:
  kinematics: diff_drive

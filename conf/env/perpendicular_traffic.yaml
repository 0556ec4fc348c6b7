# Perpendicular traffic (sgnav.sim.scenes.perpendicular_traffic): humans cross the robot's line at right
# angles from both sides, to the far edge of the square_width square.
defaults:
  - circle_crossing
  - _self_
scenario: perpendicular_traffic
condition: perpendicular

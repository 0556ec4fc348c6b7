# Parallel traffic (sgnav.sim.scenes.parallel_traffic): humans walk along the robot's line both ways in an
# open lane passage_width wide, to the square's ends; the robot as in CrowdNav, (0, -4) to (0, 4).
defaults:
  - circle_crossing
  - _self_
scenario: parallel_traffic
condition: parallel
passage_width: 3.0
square_width: 12.0  # m: the humans walk to 4-6 m from the centre, past the robot's start or goal

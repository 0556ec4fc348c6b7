# A corridor with two-way flow (sgnav.sim.scenes.corridor): walls at x = +-passage_width / 2 along the
# square, humans walking it both ways; the robot goes up its middle.
defaults:
  - circle_crossing
  - _self_
scenario: corridor
condition: corridor
passage_width: 3.0
square_width: 12.0  # m: the humans walk to 4-6 m from the centre, past the robot's start or goal

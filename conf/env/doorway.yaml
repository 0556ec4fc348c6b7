# A doorway (sgnav.sim.scenes.doorway): a wall across the robot's line at y = 0 with a passage_width gap;
# humans on both sides head through it for the point opposite them, as the robot does.
defaults:
  - circle_crossing
  - _self_
scenario: doorway
condition: doorway
passage_width: 2.0

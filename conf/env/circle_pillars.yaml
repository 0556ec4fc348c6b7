# Circle crossing with pillars: CrowdNav's circle crossing plus four square pillars (0.6 m sides) at
# (+-1.5, +-1.5), off the robot's straight line; the humans' straight lines at about 45 degrees run into
# them. No scenario module: obstacles compose with any scenario.
defaults:
  - circle_crossing
  - _self_
condition: pillars
obstacles:
  - [[1.2, 1.2], [1.8, 1.2], [1.8, 1.8], [1.2, 1.8]]
  - [[-1.8, 1.2], [-1.2, 1.2], [-1.2, 1.8], [-1.8, 1.8]]
  - [[-1.8, -1.8], [-1.2, -1.8], [-1.2, -1.2], [-1.8, -1.2]]
  - [[1.2, -1.8], [1.8, -1.8], [1.8, -1.2], [1.2, -1.2]]

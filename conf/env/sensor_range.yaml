# CrowdNav's circle crossing with a sensor that sees 4 m (the circle's radius), not across the circle.
defaults:
  - circle_crossing
  - _self_
condition: range
sensor:
  range: 4.0

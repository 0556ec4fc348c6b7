# CrowdNav's circle crossing with social-force humans (pysocialforce's model and defaults).
defaults:
  - circle_crossing
  - _self_
condition: sfm
humans:
  model: sfm

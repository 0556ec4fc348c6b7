# CrowdNav's circle crossing where a human behind another is not seen.
defaults:
  - circle_crossing
  - _self_
condition: occlusion
sensor:
  occlusion: true

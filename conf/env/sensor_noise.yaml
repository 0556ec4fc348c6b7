# CrowdNav's circle crossing with noisy detections: 0.1 m and 0.1 m/s per axis, 10% of the humans missed each step.
defaults:
  - circle_crossing
  - _self_
condition: noise
sensor:
  position_noise: 0.1
  velocity_noise: 0.1
  dropout: 0.1

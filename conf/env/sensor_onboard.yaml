# CrowdNav's circle crossing through an onboard sensor: 120 deg, 4 m, occlusion, noise and dropout together.
defaults:
  - circle_crossing
  - _self_
condition: onboard
sensor:
  fov: 2.0943951023931953
  range: 4.0
  occlusion: true
  position_noise: 0.1
  velocity_noise: 0.1
  dropout: 0.1

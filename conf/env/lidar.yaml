# Circle crossing with pillars, seen through a 360-beam 2D LiDAR (one beam per degree, 10 m) as well: 1 cm
# of range noise and 3 % of beams dropped (after social-jym's LaserNav: 1 cm + 1 % noise, 3 % salt and pepper).
defaults:
  - circle_pillars
  - _self_
condition: lidar
sensor:
  lidar:
    beams: 360
    fov: 6.283185307179586
    range: 10.0
    noise: 0.01
    dropout: 0.03

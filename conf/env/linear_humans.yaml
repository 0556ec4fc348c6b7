# CrowdNav's circle crossing with humans that walk straight to their goal at v_pref, ignoring everyone.
defaults:
  - circle_crossing
  - _self_
condition: linear
humans:
  model: linear

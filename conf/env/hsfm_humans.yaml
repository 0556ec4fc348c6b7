# CrowdNav's circle crossing with headed social force humans (Farina et al. 2017): each turns towards the
# force on it before it walks.
defaults:
  - circle_crossing
  - _self_
condition: hsfm
humans:
  model: hsfm

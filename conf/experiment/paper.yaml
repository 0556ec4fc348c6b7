# @package _global_
# The paper's hyper-parameters (Table/§4): lr 1e-5, batch 100, gamma_h 0.98, gamma_l 0.9,
# epsilon 0.5 -> 0.1 over the first 20% of training; 100k episodes (~4M frames at ~40 steps each).
train:
  lr: 0.00001
  lr_end: null
  batch_size: 100
  gamma_h: 0.98
  gamma_l: 0.9
  eps_start: 0.5
  eps_end: 0.1
  eps_fraction: 0.2
  total_frames: 4000000
  time_budget_min: null

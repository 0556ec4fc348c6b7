env:
  scenario: circle_crossing
  num_humans: 5
  robot_visible: false
  time_step: 0.25
  time_limit: 25.0
  robot_radius: 0.3
  robot_v_pref: 1.0
  human_radius: 0.3
  human_v_pref: 1.0
  circle_radius: 4.0
  square_width: 10.0
  discomfort_dist: 0.2
  reward:
    success: 10.0
    collision: -2.5
    discomfort_factor: 5.0
  orca:
    neighbor_dist: 10.0
    max_neighbors: 10
    time_horizon: 5.0
    radius_margin: 0.01
policy:
  name: sg_hdrl
  safety_space: null
  history: 3
  option_period: 2
  subgoal_distance: 2.0
  embed_dim: 50
  hidden_dim: 50
  head_sizes:
  - 150
  - 100
logger:
  backend: csv
  project: sgnav
  mode: offline
seed: 2
device: cpu
train:
  out: /work/runs/d2
  resume: null
  save_buffers: false
  time_budget_min: 60
  total_frames: 2400000
  num_envs: 32
  steps_per_batch: 4
  buffer_size: 200000
  batch_size: 100
  warmup_frames: 2000
  updates_per_batch: 2
  lr: 0.0002
  lr_end: 2.0e-05
  gamma_l: 0.9
  gamma_h: 0.98
  alpha: 0.1
  tau: 0.005
  double_dqn: true
  grad_clip: 10.0
  eps_start: 0.5
  eps_end: 0.1
  eps_fraction: 0.125
  val_interval_frames: 100000
  val_episodes: 200
  success_window: 200
  threads: 1
  snapshots: true
  progress: false

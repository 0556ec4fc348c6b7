env:
  scenario: circle_crossing
  condition: paper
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
  diversity:
    mode: gaussian
    v_pref:
      mean: 1.0
      std: 0.15
      low: 0.7
      high: 1.3
    radius:
      mean: 0.3
      std: 0.05
      low: 0.2
      high: 0.4
    time_horizon:
      mean: 5.0
      std: 1.5
      low: 2.0
      high: 8.0
    neighbor_dist:
      mean: 10.0
      std: 2.0
      low: 6.0
      high: 14.0
policy:
  name: sarl
  safety_space: null
  history: null
  option_period: null
  subgoal_distance: null
  embed_dim: null
  hidden_dim: null
  head_sizes: null
  demo_frames: null
  goal_shaping: null
  gamma_l: null
  total_frames: null
  eps_fraction: null
  value_net:
    mlp1:
    - 150
    - 100
    mlp2:
    - 100
    - 50
    attention:
    - 100
    - 100
    mlp3:
    - 150
    - 100
    - 100
    global_state: true
  local_map: null
  lookahead:
    gamma: 0.9
    reward_scale: 0.1
    query_env: false
checkpoint: experiments/checkpoints/sarl_paper5_seed2.pt
device: cpu
eval:
  episodes: 500
  seed: 1000
  num_envs: 500
  gamma: 0.9
  out: experiments/results/paper_trained/paper/sarl_paper5_seed2
  progress: false
  threads: 1
  method: null
table1:
  seed: 2
  train: paper
  run: sarl_paper5_seed2
  checkpoint: experiments/checkpoints/sarl_paper5_seed2.pt

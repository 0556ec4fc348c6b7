env:
  scenario: circle_crossing
  condition: circle
  num_humans: 5
  num_humans_min: null
  robot_visible: false
  time_step: 0.25
  time_limit: 25.0
  robot_radius: 0.3
  robot_v_pref: 1.0
  robot:
    kinematics: holonomic
    rotation_limit: 1.0471975511965976
    wheel_base: 0.7
  sensor:
    fov: 6.283185307179586
    range: null
    occlusion: false
    position_noise: 0.0
    velocity_noise: 0.0
    dropout: 0.0
    lidar:
      beams: 0
      fov: 6.283185307179586
      range: 10.0
      noise: 0.0
      dropout: 0.0
  human_radius: 0.3
  human_v_pref: 1.0
  circle_radius: 4.0
  square_width: 10.0
  passage_width: 3.0
  discomfort_dist: 0.2
  obstacles: []
  obstacle_points: 0
  reward:
    success: 10.0
    collision: -2.5
    discomfort_factor: 5.0
  orca:
    neighbor_dist: 10.0
    max_neighbors: 10
    time_horizon: 5.0
    radius_margin: 0.01
    time_horizon_obst: 5.0
  diversity:
    mode: none
    v_pref:
      mean: 1.0
      std: 0.0
      low: 1.0
      high: 1.0
    radius:
      mean: 0.3
      std: 0.0
      low: 0.3
      high: 0.3
    time_horizon:
      mean: 5.0
      std: 0.0
      low: 5.0
      high: 5.0
    neighbor_dist:
      mean: 10.0
      std: 0.0
      low: 10.0
      high: 10.0
    sfm:
      relaxation_time: null
      social_factor: null
      obstacle_factor: null
    hsfm:
      mass: null
      tau: null
      a: null
      b: null
  humans:
    model: orca
    mixture:
      orca: 1.0
      sfm: 0.0
      linear: 0.0
      static: 0.0
      hsfm: 0.0
    reactivity: 1.0
    sfm:
      relaxation_time: 0.5
      goal_threshold: 0.2
      social_factor: 5.1
      lambda_importance: 2.0
      gamma: 0.35
      'n': 2.0
      n_prime: 3.0
      obstacle_factor: 10.0
      obstacle_sigma: 0.2
      obstacle_threshold: 3.0
      resolution: 10.0
      stop_distance: 0.5
    hsfm:
      mass: 75.0
      tau: 0.5
      a: 2000.0
      b: 0.08
      a_wall: 2000.0
      b_wall: 0.08
      k1: 120000.0
      k2: 240000.0
      k_o: 1.0
      k_d: 500.0
      alpha: 3.0
      k_lambda: 0.1
      max_substep: 0.01
policy:
  name: sg_hdrl
  safety_space: null
  obstacle_nodes: null
  history: 3
  option_period: 2
  subgoal_distance: 2.0
  embed_dim: 50
  hidden_dim: 50
  head_sizes:
  - 150
  - 100
  demo_frames: null
  goal_shaping: null
  gamma_l: 0.9
  total_frames: null
  eps_fraction: null
  value_net: null
  local_map: null
  lookahead: null
checkpoint: outputs/full_schedule/alpha0.5_60min_seed10/best.pt
device: cpu
eval:
  episodes: 500
  seed: 1000
  num_envs: 500
  gamma: 0.9
  out: experiments/results/sg_hdrl_schedule/alpha0.5_60min_seed10
  progress: false
  threads: null
  method: null

# SARL (CrowdNav): value network with attention pooling over the humans; one-step lookahead.
name: sarl
safety_space: null
obstacle_nodes: null  # true: the network also reads env.obstacle_points, each point a static human of radius 0 (null: humans only)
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
value_net:                 # CrowdNav policy.config [sarl]
  mlp1: [150, 100]         # pair embedding e (ReLU after the last layer)
  mlp2: [100, 50]          # pair feature f
  attention: [100, 100]    # score MLP on [e, mean e], then one output
  mlp3: [150, 100, 100]    # value MLP on [self state, attended f], then one output
  global_state: true
local_map: null
lookahead:
  gamma: 0.9               # per second at v_pref: one step discounts by gamma^(dt * v_pref)
  reward_scale: 0.1        # values in CrowdNav's reward units (paper Eq. 8 / 10), so its learning rates apply
  query_env: false         # true: the simulator's true next human states instead of constant velocity

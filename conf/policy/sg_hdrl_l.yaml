# SG-HDRL-L (the paper's RN-ST-GANet): the low level alone, extrinsic reward only.
name: sg_hdrl_l
safety_space: null
obstacle_nodes: null  # true: the network also reads env.obstacle_points, each point a static human of radius 0 (null: humans only)
history: 3                 # T: frames t-T .. t of the humans
option_period: null
subgoal_distance: null
embed_dim: 50              # state embeddings and W_q, W_k, W_v, W_p
hidden_dim: 50             # LSTM hidden size
head_sizes: [150, 100]     # hidden layers of the three-layer Q head
demo_frames: 100000         # training: the first frames are the ORCA robot's (warm start; null: none)
goal_shaping: null         # training: potential-based shaping -weight * distance to goal (per m; null: none)
gamma_l: 0.974             # training: discount per step, CrowdNav's 0.9 per second (0.9^(dt v_pref))
total_frames: 6000000      # training: its schedule's length (null: train.total_frames's default)
eps_fraction: 0.05         # training: epsilon over its first 5% (300k frames; null: train's default)
value_net: null
local_map: null
lookahead: null

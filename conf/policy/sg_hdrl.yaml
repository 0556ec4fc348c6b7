# SG-HDRL: high level picks one of 6 subgoals every option_period steps, low level one of 81 actions.
name: sg_hdrl              # the registry name this option builds (python -m sgnav.eval policy=NAME)
safety_space: null
obstacle_nodes: null  # true: the network also reads env.obstacle_points, each point a static human of radius 0 (null: humans only)
history: 3                 # T: frames t-T .. t of the humans
option_period: 2           # c: the high level picks a subgoal every this many steps
subgoal_distance: 2.0      # m: 5 subgoals this far away, from 90 deg right to 90 deg left of the goal direction, and one at the robot
embed_dim: 50              # state embeddings and W_q, W_k, W_v, W_p
hidden_dim: 50             # LSTM hidden size
head_sizes: [150, 100]     # hidden layers of the three-layer Q head
demo_frames: null
goal_shaping: null
gamma_l: 0.9               # training: the low level's discount per step (paper: gamma_l 0.9)
total_frames: null         # training: its schedule's length (null: train.total_frames's default)
eps_fraction: null         # training: epsilon's share of the schedule (null: train's default)
value_net: null
local_map: null
lookahead: null

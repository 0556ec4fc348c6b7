# The robot heads straight for its goal at v_pref, ignoring the humans.
name: linear
safety_space: null
obstacle_nodes: null  # for the learned networks only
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
value_net: null
local_map: null
lookahead: null

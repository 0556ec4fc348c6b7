# The robot runs ORCA towards its goal, seeing the humans (who ignore an invisible robot).
name: orca
safety_space: 0.0   # m added to every ORCA radius; CrowdNav tests with 0, its IL demonstrator uses 0.15
obstacle_nodes: null  # for the learned networks only (this one plans around the map's obstacles itself)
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

# CrowdNav's CrowdSim (square_crossing); lengths m, speeds m/s, times s. Reward: paper Eq. 8 (CrowdNav's / 10).
scenario: square_crossing
condition: square   # this condition's name in run names (<policy>_square5) and result tables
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
passage_width: 3.0         # m: a lane's or a corridor's width, a doorway's gap (the scenario modules; CrowdNav's two ignore it)
discomfort_dist: 0.2
obstacles: []               # static polygons the humans' ORCA avoids and the robot collides with: [[[x, y], ...], ...] (m), counter-clockwise; 2 vertices = a segment
obstacle_points: 0          # the robot observes the closest point of its K nearest obstacle edges (key obstacle_points [B, K, 3]); 0: no such key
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
# Per-human attributes drawn per episode (a pure function of the scenario seed): none (CrowdNav's
# identical humans), uniform (CrowdNav's randomize_attributes: v_pref U(0.5, 1.5), radius U(0.3, 0.5)) or
# gaussian (the truncated Gaussians below; see env/paper.yaml). The Gaussians are read only in gaussian mode.
diversity:
  mode: none
  v_pref: {mean: 1.0, std: 0.0, low: 1.0, high: 1.0}
  radius: {mean: 0.3, std: 0.0, low: 0.3, high: 0.3}
  time_horizon: {mean: 5.0, std: 0.0, low: 5.0, high: 5.0}
  neighbor_dist: {mean: 10.0, std: 0.0, low: 10.0, high: 10.0}

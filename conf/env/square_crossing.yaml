# CrowdNav's CrowdSim (square_crossing); lengths m, speeds m/s, times s. Reward: paper Eq. 8 (CrowdNav's / 10).
scenario: square_crossing
condition: square   # this condition's name in run names (<policy>_square5) and result tables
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
  # Each human's own social force parameters (gaussian mode only; null: env.humans' value for every human).
  sfm: {relaxation_time: null, social_factor: null, obstacle_factor: null}  # s, -, -: each a {mean, std, low, high}
  hsfm: {mass: null, tau: null, a: null, b: null}  # kg, s, N, m: each a {mean, std, low, high}
# How the humans move (sgnav.sim.human_models): every human one model, or a mixture drawn per human and
# episode from the scenario seed; which humans see the robot when robot_visible is on.
humans:
  model: orca              # orca (CrowdNav's) | sfm (social force, as pysocialforce) | hsfm (headed social force, Farina et al. 2017) | linear (straight to the goal at v_pref) | static | mixture
  mixture: {orca: 1.0, sfm: 0.0, linear: 0.0, static: 0.0, hsfm: 0.0}  # read in mixture mode: each human's odds of each model (sum 1)
  reactivity: 1.0          # probability that a human sees the robot when robot_visible is true (1: all, CrowdNav's)
  sfm:                     # pysocialforce 1.1.2's defaults (its default.toml); s, m, per unit mass
    relaxation_time: 0.5   # s: the desired force relaxes the velocity towards v_pref at the goal over this time
    goal_threshold: 0.2    # m: closer to the goal the desired force only brakes
    social_factor: 5.1     # the social force's weight
    lambda_importance: 2.0 # weight of the relative velocity in the interaction direction (Moussaid et al. 2009)
    gamma: 0.35            # B = gamma * |interaction|
    n: 2.0                 # angular interaction width
    n_prime: 3.0           # velocity interaction width
    obstacle_factor: 10.0  # the obstacle force's weight
    obstacle_sigma: 0.2    # m: decay length of the obstacle force
    obstacle_threshold: 3.0  # m: obstacle points farther than this + the radius exert nothing
    resolution: 10.0       # obstacle points per m of edge
    stop_distance: 0.5     # m: a human this close to its goal stops
  hsfm:                    # Farina et al. 2017's headed social force model, social-jym's default values; kg, N, m, s
    mass: 75.0             # kg
    tau: 0.5               # s: relaxation time of the desired force
    a: 2000.0              # N: repulsion from another human (Helbing et al. 2000's A)
    b: 0.08                # m: its decay length (B)
    a_wall: 2000.0         # N: repulsion from an obstacle edge
    b_wall: 0.08           # m: its decay length
    k1: 120000.0           # kg/s^2: body contact (when overlapping)
    k2: 240000.0           # kg/(m s): sliding friction (when overlapping)
    k_o: 1.0               # weight of the interaction forces across the heading
    k_d: 500.0             # kg/s: damping of the sideways velocity
    alpha: 3.0             # the heading controller's damping ratio parameter
    k_lambda: 0.1          # the heading controller's stiffness per N of force
    max_substep: 0.01      # s: the model is integrated in sub-steps of at most this

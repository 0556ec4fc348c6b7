# python -m sgnav.bridge role=robot car_id=robot checkpoint=PATH     (one process per car / role)
# python -m sgnav.bridge role=sil                                     (make sil: the whole fleet on 127.0.0.1)
# Lengths m, speeds m/s, times s (simulation time: wall time x clock.time_scale).
defaults:
  - env: circle_crossing
  - policy: sg_hdrl
  - override hydra/job_logging: stdout
  - _self_

role: robot              # router | world | robot | orca | driver | mocap | recorder | gcs | estop | sil
car_id: robot            # [a-z0-9_]+; the fleet is robot, car_0 .. car_{env.num_humans - 1}
checkpoint: null         # the robot's policy checkpoint (null for policies without one, e.g. orca)
seed: 1000               # scenario seed: every car's start and goal (test episode k is 1000 + k)
out: outputs/bridge      # status files, the world's record, the recorder's log, outcome.json
device: cpu                # cpu, cuda, cuda:N: where the robot policy runs

zenoh:
  config_file: null              # a Zenoh JSON5 file (conf/zenoh/{router,car}.json5) instead of the keys below
  endpoint: tcp/127.0.0.1:7447   # the ground station's router listens here; cars connect to it
  lease_ms: 3000           # Zenoh session lease: a peer silent this long is dropped
  connect_timeout_ms: 5000  # how long a node tries to reach the router at start
  accept_untyped: false          # accept payloads whose encoding names no ROS type (some bridges)
  tls:                   # a real fleet: mutual TLS on every link and the router's access-control list (sgnav.bridge.access)
    enabled: false       # true needs a tls/HOST:PORT endpoint and the fleet's certificates (make certs)
    certs: certs         # the fleet's certificate folder: ca.crt and <identity>.key / <identity>.crt
    identity: null       # this node's certificate name; null: its role's (router, commander, gcs, world, mocap; a driver: its car id)

commands:                # how every car's cmd_vel is written and read (REP 103/105)
  frame: map             # map: world-frame velocity; base_link: the car's body frame (x forward, y left)
  message: twist_stamped # twist_stamped | twist (plain geometry_msgs/Twist, read in base_link)
  per_car: {}            # per-car exceptions, e.g. {car_0: {frame: base_link, message: twist}}

driver:                  # role=driver, on the car: its cmd_vel through CarSafety to the motors' controller
  output: mavlink        # mavlink (PX4 / ArduPilot over pymavlink) | ros2 (the car's own ROS 2 cmd_vel)
  rate_hz: 20            # setpoint stream; autopilots fail safe below ~2 Hz (PX4 offboard), keep >= 10
  mavlink:
    url: udpout:127.0.0.1:14540   # pymavlink connection: udpout:HOST:PORT, tcp:HOST:PORT, /dev/ttyTHS1 (with baud)
    baud: 921600         # serial links only
    frame: local_ned     # local_ned: world velocity as north-east-down; body_ned: the car's forward-right-down
    target_system: 1     # the autopilot's MAVLink system and component ids
    target_component: 1    # the autopilot component (1)
    source_system: 1     # ours: the autopilot's system id, component 191 (MAV_COMP_ID_ONBOARD_COMPUTER)
    source_component: 191  # our component id (191: an onboard controller)
  ros2:
    key: "{car}/cmd_vel" # Zenoh key of the car's ROS 2 cmd_vel (zenoh-bridge-ros2dds maps /car_0/cmd_vel to car_0/cmd_vel)
    message: twist       # twist | twist_stamped, in the car's base_link

ros2:                    # how the ROS 2 topics we speak (a car's cmd_vel, the capture's poses) map to Zenoh keys
  transport: zenoh_bridge  # zenoh_bridge: zenoh-bridge-ros2dds' keys (the topic name); rmw_zenoh: ROS 2's own middleware (rmw_zenoh_cpp >= 0.2.4)
  domain: 0              # ROS_DOMAIN_ID: the first chunk of rmw_zenoh's keys
  node: sgnav_bridge     # the ROS node name our rmw_zenoh publishers announce (liveliness)

mocap:                   # role=mocap: motion-capture PoseStamped per car in, our Odometry out
  pose_key: "vrpn_mocap/{car}/pose"   # Zenoh key of each car's PoseStamped ({car}: the car id)
  frame_id: map          # the poses' header.frame_id: the world frame of the capture volume
  stale_timeout: 0.2     # no accepted pose this long (node clock) -> that car's state is no longer published
  max_speed: 3.0         # m/s between two poses; a faster move is a jump (a marker swap), rejected
  reacquire_after: 10    # consecutive jump rejections after which the new position is taken (the car was moved)
  velocity_cutoff_hz: 4.0  # first-order low-pass on the finite-difference velocity

clock:
  time_scale: 1.0        # simulation seconds per wall second, the same in every process
  output_hz: 20          # car nodes: safety checks and command stream
  state_hz: 20           # world: Odometry of every car (the motion-capture stand-in)
  physics_hz: 40         # world: integration of the commanded velocities
  heartbeat_hz: 10       # router: ground-station heartbeat on sgnav/heartbeat
  status_hz: 2           # every node: its health (level, stops, counters) on sgnav/<node>/status (wall Hz; 0: none)
  start_timeout: 60      # world: wait this long (wall s) for every car to be alive

safety:
  cmd_timeout: 0.6       # car driver: at standstill once the last valid command is this old
  state_timeout: 0.3     # own state older than this -> stop (policy node)
  neighbour_timeout: 0.75  # another car's state older than the history window (T dt) -> stop
  heartbeat_timeout: 0.5   # no ground-station heartbeat this long -> stop (car driver)
  max_speed: 1.5           # m/s, every command is clamped to this speed, keeping its direction
  max_accel: 8.0         # car driver's acceleration limit (m/s^2)
  release_hold: 0.3      # policy node: command zero this long after an e-stop release, so that every driver
                         #   has the release before a non-zero command (which makes it refuse one) reaches it

world:
  noise_std: 0.0         # Gaussian noise on published positions (m)
  latency: 0.0           # published states are this old (s)
  freeze_car: null       # fault injection: stop publishing this car's state ...
  freeze_at: null        # ... from this simulation time on
  autopilot_car: null    # this car moves by the MAVLink velocity setpoints received on autopilot_url (SIL through
  autopilot_url: null    #   role=driver), as an autopilot would, e.g. robot and udpin:127.0.0.1:14540
  autopilot_timeout: 0.5 # no setpoint this long -> that car stops (PX4's offboard loss timeout is 0.5-1 s)

gcs:                     # role=gcs: the ground control station in the browser
  host: 127.0.0.1        # where its web server listens (0.0.0.0 for the fleet's network: then put it behind TLS)
  port: 8080             # its port (0: any free one, written to out/gcs.json)
  rate_hz: 10            # snapshots of the fleet pushed to the page
  trail: 400             # states kept per car for its trail

estop:
  value: true            # true engages, false releases (refused while the car is commanded to move)
  fleet: true            # sgnav/estop for everyone, else sgnav/<car_id>/estop

sil:
  timeout: 120           # wall seconds for the whole episode
  stop_grace: 20         # wall seconds a node has to exit after SIGTERM before it is killed (~2 s when quiet)
  driver: none           # none | mavlink: the robot's commands go through role=driver and MAVLink to the world
  recorder: true           # also run role=recorder in the episode
  compare: true          # also run the same seed in the in-process simulator and report the deviation
  track_tolerance: 0.5   # m: the SIL path tracks the in-process one until they are this far apart

hydra:
  callbacks:
    validate:                # refuse a bad config (type, range, NaN, unknown key) before anything runs
      _target_: sgnav.config.cli.ValidateConfig
      schema: bridge
  output_subdir: null
  run:
    dir: .
  job:
    chdir: false

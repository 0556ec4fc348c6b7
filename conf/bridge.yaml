# python -m sgnav.bridge role=robot car_id=robot checkpoint=PATH     (one process per car / role)
# python -m sgnav.bridge role=sil                                     (make sil: the whole fleet on 127.0.0.1)
# Lengths m, speeds m/s, times s (simulation time: wall time x clock.time_scale).
defaults:
  - env: circle_crossing
  - policy: sg_hdrl
  - override hydra/job_logging: stdout
  - _self_

role: robot              # router | world | robot | orca | recorder | estop | sil
car_id: robot            # [a-z0-9_]+; the fleet is robot, car_0 .. car_{env.num_humans - 1}
checkpoint: null         # the robot's policy checkpoint (null for policies without one, e.g. orca)
seed: 1000               # scenario seed: every car's start and goal (test episode k is 1000 + k)
out: outputs/bridge      # status files, the world's record, the recorder's log, outcome.json
device: cpu

zenoh:
  config_file: null              # a Zenoh JSON5 file (conf/zenoh/{router,car}.json5) instead of the keys below
  endpoint: tcp/127.0.0.1:7447   # the ground station's router listens here; cars connect to it
  lease_ms: 3000
  connect_timeout_ms: 5000
  accept_untyped: false          # accept payloads whose encoding names no ROS type (some bridges)

clock:
  time_scale: 1.0        # simulation seconds per wall second, the same in every process
  output_hz: 20          # car nodes: safety checks and command stream
  state_hz: 20           # world: Odometry of every car (the motion-capture stand-in)
  physics_hz: 40         # world: integration of the commanded velocities
  heartbeat_hz: 10       # router: ground-station heartbeat on sgnav/heartbeat
  start_timeout: 60      # world: wait this long (wall s) for every car to be alive

safety:
  cmd_timeout: 0.6       # car driver: at standstill once the last valid command is this old
  state_timeout: 0.3     # own state older than this -> stop (policy node)
  neighbour_timeout: 0.75  # another car's state older than the history window (T dt) -> stop
  heartbeat_timeout: 0.5   # no ground-station heartbeat this long -> stop (car driver)
  max_speed: 1.5
  max_accel: 8.0         # car driver's acceleration limit (m/s^2)

world:
  noise_std: 0.0         # Gaussian noise on published positions (m)
  latency: 0.0           # published states are this old (s)
  freeze_car: null       # fault injection: stop publishing this car's state ...
  freeze_at: null        # ... from this simulation time on

estop:
  value: true            # true engages, false releases (refused while the car is commanded to move)
  fleet: true            # sgnav/estop for everyone, else sgnav/<car_id>/estop

sil:
  timeout: 120           # wall seconds for the whole episode
  recorder: true
  compare: true          # also run the same seed in the in-process simulator and report the deviation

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

# python -m sgnav.bench : JSON lines of env steps/s, beside a CrowdNav-style reference measured in the same run.
defaults:
  - env: circle_crossing
  - override hydra/job_logging: none
  - _self_

bench:
  num_envs: [1, 64, 256, 1024, 4096, 16384]   # the compiled CPU step (backend numba)
  torch_num_envs: [1, 1024, 4096]             # the tensor step (backend torch, what CUDA runs)
  backends: [numba, torch]  # simulator backends to time (numba: the compiled CPU step; torch: the tensor step)
  # 20 humans do not fit CrowdNav's 4 m circle (its rejection sampler cannot place them): use 6 m.
  # [] skips the simulator measurements (make bench-train: the training loops alone).
  crowds:
    - {num_humans: 5, circle_radius: 4.0}
    - {num_humans: 10, circle_radius: 4.0}
    - {num_humans: 20, circle_radius: 6.0}
  action: 0                 # fixed action index for every env (0 = stand still, as CrowdNav's zero-action run)
  min_seconds: 2.0          # time each configuration at least this long (after warm-up)
  warmup_steps: 3          # steps before timing each configuration (compiles the kernels)
  reference: true           # also time the CrowdNav-style reference (needs pyrvo, the dev extra)
  reference_seconds: 3.0   # time the reference at least this long
  threads: null             # torch threads; null keeps torch's default (all cores)
  profile: true             # also emit ms per step in each ORCA phase of the torch backend (torch.profiler)
  overhead_envs: 256        # time each layer of a step and of a partial reset at this batch (0: skip)
  overhead_resets: 4        # rows of that partial reset (about what 256 envs reset per step)
  rvo2_scenes: 200          # ORCA alone on the env's crowd states: RVO2's doStep vs the kernel (0: skip)
  profile_steps: 10        # steps profiled per configuration
  policies: [sg_hdrl, sg_hdrl_l, lm_sarl, sarl]   # greedy decisions/s, batch-1 latency, training throughput
  policy_batches: [64, 1024]  # batches of the decisions/s measurement
  latency_repeats: 200     # batch-1 decisions timed for the latency
  update_repeats: 20       # low-level gradient updates per round of dqn_update_ms, ours against torchrl's DQNLoss (0: skip)
  train_minutes: 0.5        # length of the training-throughput run per policy and collector (0: skip)
  train_collectors: [sync, async]   # one process, or collection in a second process (train.collector)
  train_parallel_levels: [false, true]   # train.parallel_levels of each run (true: sg_hdrl only, the one with two levels)
  bridge_messages: 500      # cmd_vel messages for the bridge's loopback latency (0: skip)
  # The plain step first (the others are compared to it at each batch), then the new scenes, human models, kinematics and sensors (conf/env options), beside their per-scene reference ([] skips them).
  scenes: [circle_crossing, corridor, doorway, circle_pillars, parallel_traffic, perpendicular_traffic, sfm_humans, hsfm_humans, mixed_humans, unicycle_robot, diff_drive_robot, sensor_onboard, lidar]
  scene_num_envs: [1, 4096, 16384]  # batches of the compiled step per scene (the largest: the plain step's best)
  # At each batch the env and the scene's references take turns, so that a ratio is measured under one machine speed (sgnav.bench_rounds): rates are the rounds' medians, ratios the medians of the rounds' ratios.
  scene_rounds: 5
  scene_round_seconds: 0.6   # each workload's time per round

hydra:
  callbacks:
    validate:                # refuse a bad config (type, range, NaN, unknown key) before anything runs
      _target_: sgnav.config.cli.ValidateConfig
      schema: bench
  output_subdir: null
  run:
    dir: .
  job:
    chdir: false

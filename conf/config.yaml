# python -m sgnav.train policy=sg_hdrl env.num_humans=5 ...   (make train)
# Defaults are tuned for this 2-core machine; experiment=paper sets the paper's hyper-parameters.
defaults:
  - env: circle_crossing
  - policy: sg_hdrl
  - logger: csv
  - _self_
  - experiment: null         # after _self_: an experiment overrides the train defaults below
  - override hydra/job_logging: stdout

seed: 0                    # the run's seed: networks, exploration, sampling; training scenarios are 2000, 2001, ... whatever the seed
device: cpu                # cpu, cuda, cuda:N (refused where this machine has no such device)

train:
  out: ${hydra:runtime.output_dir}   # the run's folder (one per job in -m sweeps)
  resume: null               # path of a checkpoint to continue from (counters, epsilon, optimisers, RNG, buffers)
  save_buffers: false        # also dump the replay buffers beside the checkpoint (for exact resumption)
  time_budget_min: 60        # stop cleanly after this many minutes (null: no limit)
  # env frames (the paper: 4-5M), the policy's own if it names one (sg_hdrl_l: 6M); epsilon and lr are relative to it
  total_frames: ${sgnav_default:${policy.total_frames},4800000}
  collector: sync           # sync: collect and learn in one process; async: collect in a second process
  num_envs: 32             # environments stepped together by the collector
  steps_per_batch: 4         # collector batch = num_envs * steps_per_batch frames
  buffer_size: 200000      # replay buffer capacity, transitions (per level)
  batch_size: 100          # transitions per gradient update
  warmup_frames: 2000      # frames collected before the first update
  updates_per_batch: 2       # gradient updates per collector batch (per level)
  lr: 0.0002               # Adam learning rate at the start
  lr_end: 0.00002            # Adam lr decays linearly to this over total_frames (null: constant lr)
  gamma_l: ${policy.gamma_l} # low level, per step: the policy's (sg_hdrl 0.9, the paper's; sg_hdrl_l 0.974)
  gamma_h: 0.98              # high level, per decision
  alpha: 0.1                 # weight of the intrinsic reward in R_L = R_E + alpha * R_I
  tau: 0.005                 # soft target update per gradient step
  double_dqn: true         # double DQN targets (the online network picks, the target network values)
  demo_weight: 1.0           # with policy.demo_frames: weight of DQfD's large-margin loss on the demonstrations
  demo_margin: 0.8           # its margin (DQfD's), in Q units
  demo_updates: 10000        # extra updates (per level) on the demonstrations alone when they end (pre-training)
  demo_ratio: 0.25           # share of each low-level batch drawn from the demonstrations, kept for the whole run
  grad_clip: 10.0          # gradient norm clip
  eps_start: 0.5           # epsilon-greedy exploration at the start
  eps_end: 0.1             # ... and after its decay
  # epsilon decays linearly over this fraction of total_frames (300k frames), the policy's own if it names one
  eps_fraction: ${sgnav_default:${policy.eps_fraction},0.0625}
  val_interval_frames: 100000  # validate (and checkpoint) every this many frames
  val_episodes: 1000         # validation scenario seeds 0 .. 999 (best.pt is chosen on them; test seeds start at 1000)
  # best.pt: of the validations within this much of the best success rate, the quickest to the goal (sgnav.selection)
  select_margin: 0.005
  success_window: 200        # training success rate over the last episodes
  threads: 1                 # torch threads; on 2 cores one is as fast as two and leaves a core free
  val_threads: null          # threads of each validation, which the learner and collector wait for (null: every core)
  parallel_levels: false     # sg_hdrl: the two levels' gradient steps at once, in two threads (same run, bit for bit)
  snapshots: false           # keep a copy of every validated checkpoint in snapshots/ (test-set learning curve)
  progress: true           # a progress bar on stderr
  imitation:                 # lm_sarl / sarl: pretraining on ORCA-robot demonstrations (CrowdNav train.config)
    episodes: 3000           # training scenarios 2000 .. 4999; time-outs are dropped
    safety_space: 0.15       # m, the ORCA demonstrator's margin when the robot is invisible
    epochs: 50             # passes over the demonstrations
    lr: 0.01                 # SGD with momentum
    momentum: 0.9          # SGD momentum
    batch_size: 100        # states per SGD step
  value:                     # lm_sarl / sarl: TD learning of V(s); the keys above apply unless named here
    total_frames: 600000     # ~12k episodes (CrowdNav: 10k); epsilon is relative to this
    eps_fraction: 0.4        # epsilon 0.5 -> 0.1 over the first 40% (CrowdNav: 4000 of 10000 episodes)
    lr: 0.001                # SGD with momentum, as CrowdNav (its maintainers found it better than Adam)
    momentum: 0.9          # SGD momentum
    updates_per_batch: 32    # batches of batch_size per collector batch of 128 frames (CrowdNav: 100 per episode)
    target_update_frames: 2500   # copy V into the target every this many frames (CrowdNav: 50 episodes)
    val_interval_frames: 50000  # validate (and checkpoint) every this many frames
    val_episodes: 200        # validation seeds 0 .. 199 (the lookahead makes each episode dearer than a DQN step)

hydra:
  callbacks:
    validate:                # refuse a bad config (type, range, NaN, unknown key) before anything runs
      _target_: sgnav.config.cli.ValidateConfig
      schema: train
  run:
    dir: outputs/train/${policy.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/train/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.override_dirname}
  job:
    chdir: false

# python -m sgnav.eval policy=NAME checkpoint=PATH env.num_humans=5 eval.episodes=500 eval.seed=1000 eval.out=DIR
defaults:
  - env: circle_crossing
  - policy: orca
  - override hydra/job_logging: stdout
  - _self_

checkpoint: null           # a learned policy's checkpoint (.pt); null for orca and linear
device: cpu                # cpu, cuda, cuda:N
eval:
  episodes: 500            # episodes, scenario seeds eval.seed .. eval.seed + episodes - 1
  seed: 1000        # scenario seeds: val 0, test 1000, train 2000 (+ episode index)
  num_envs: 500     # episodes run in parallel
  gamma: 0.9        # CrowdNav's discount for return_mean: sum gamma^(t * dt * v_pref) r_t
  out: outputs/eval        # folder for metrics.json, episodes.csv and config.yaml
  progress: true           # a progress bar on stderr
  threads: null    # torch threads (null: torch's default); 1 per job in parallel sweeps
  method: null     # the row this evaluation fills in the result tables (null: the policy's name)

hydra:
  callbacks:
    validate:                # refuse a bad config (type, range, NaN, unknown key) before anything runs
      _target_: sgnav.config.cli.ValidateConfig
      schema: eval
  output_subdir: null
  run:
    dir: .
  job:
    chdir: false

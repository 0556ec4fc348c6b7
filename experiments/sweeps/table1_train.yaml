# Train the learned methods of Table 1 with three seeds each (each run stops at train.time_budget_min).
#   python -m sgnav.train -m --config-dir experiments/sweeps --config-name table1_train hydra/launcher=local
# Add env=paper to train under the paper's conditions (runs <policy>_paper5[_seedK]).
# 12 runs of 60 minutes: ~6 hours on 2 cores (n_jobs=2), one round on a cluster (hydra/launcher=slurm).
# Then evaluate them with table1.yaml and table1.checkpoint='multirun/table1_train/${table1.run}/best.pt'.
defaults:
  - config
  - _self_

train:
  out: ${hydra:runtime.output_dir}
  progress: false
  val_threads: 1             # n_jobs runs side by side: a validation keeps to its run's core

hydra:
  sweeper:
    params:
      policy: lm_sarl,sarl,sg_hdrl_l,sg_hdrl
      seed: 0,1,2
  sweep:
    dir: multirun/table1_train
    subdir: ${sgnav_run:${policy.name},${env.condition},${env.num_humans},${seed}}

# Table 1: every method on circle crossing with 5 humans, 500 test episodes (seeds 1000..1499).
#   python -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1              # shipped checkpoints
#   python -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1 policy=sg_hdrl table1.seed=1,2
#   python -m sgnav.report table1                                       # -> experiments/results/table1.{md,csv}
# Add hydra/launcher=local to run the evaluations in parallel. To evaluate runs of table1_train.yaml:
#   table1.checkpoint='multirun/table1_train/${table1.run}/best.pt' (quoted, so the shell keeps the ${}).
defaults:
  - eval
  - _self_

table1:
  seed: 0                                            # training seed of the checkpoint
  train: circle                                      # condition the checkpoint was trained in (env.condition)
  run: ${sgnav_run:${policy.name},${table1.train},${env.num_humans},${table1.seed}}
  checkpoint: experiments/checkpoints/${table1.run}.pt

checkpoint: ${sgnav_checkpoint:${policy.name},${table1.checkpoint}}   # null for ORCA
eval:
  episodes: 500
  seed: 1000
  out: experiments/results/table1/${table1.run}
  progress: false
  threads: 1

hydra:
  sweeper:
    params:
      policy: orca,lm_sarl,sarl,sg_hdrl_l,sg_hdrl
  sweep:
    dir: multirun/table1/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${table1.run}

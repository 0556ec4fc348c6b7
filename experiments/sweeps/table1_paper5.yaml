# Table 1 under the paper's conditions: the checkpoints trained in env=paper (<policy>_paper5[_seedK]) and
# ORCA on the 500 test episodes of env=paper (make table1 ENV=paper):
#   python -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1_paper5
#   python -m sgnav.report table1 --condition paper --results experiments/results/paper_trained/paper \
#       --out experiments/results/paper_trained --notes experiments/sweeps/table1_paper5_notes.md
defaults:
  - table1_paper
  - _self_

table1:
  train: paper

eval:
  out: experiments/results/paper_trained/paper/${table1.run}

hydra:
  sweep:
    dir: multirun/table1_paper5/${now:%Y-%m-%d_%H-%M-%S}

# The checkpoints trained under CrowdNav's identical humans (<policy>_circle5) tested under the paper's
# conditions (env=paper: diverse ORCA humans), 500 test episodes, beside Table 1:
#   python -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1_paper
#   -> experiments/results/paper/<policy>_circle5[_seedK]/metrics.json
# table1_paper5.yaml tests the checkpoints trained under the paper's conditions there.
defaults:
  - table1
  - override env: paper
  - _self_

eval:
  out: experiments/results/paper/${table1.run}

hydra:
  sweep:
    dir: multirun/table1_paper/${now:%Y-%m-%d_%H-%M-%S}

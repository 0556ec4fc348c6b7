# The checkpoints trained under the paper's conditions (<policy>_paper5[_seedK]) tested under CrowdNav's
# (identical humans), 500 test episodes: the fourth cell of each method's 2x2 (make cross).
#   python -m sgnav.eval -m --config-dir experiments/sweeps --config-name table1_paper5_circle
#   -> experiments/results/paper_trained/circle/<policy>_paper5[_seedK]/metrics.json
defaults:
  - table1
  - _self_

table1:
  train: paper

eval:
  out: experiments/results/paper_trained/circle/${table1.run}

hydra:
  sweeper:
    params:
      policy: lm_sarl,sarl,sg_hdrl_l,sg_hdrl   # ORCA is not trained: its CrowdNav row is Table 1's
  sweep:
    dir: multirun/table1_paper5_circle/${now:%Y-%m-%d_%H-%M-%S}

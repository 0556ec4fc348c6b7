# Parallel runs on this machine with joblib (pip install "sgnav[sweep]"):
#   python -m sgnav.train -m hydra/launcher=local seed=0,1,2
# n_jobs runs at once; training uses train.threads=1 per run (table1_train.yaml also train.val_threads=1)
# and the sweeps set eval.threads=1, so
# n_jobs = number of cores does not oversubscribe them. Change n_jobs to your core count.
defaults:
  - joblib

n_jobs: 2
backend: loky
prefer: processes

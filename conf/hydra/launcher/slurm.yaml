# SLURM through submitit (pip install "sgnav[sweep]"): one job per run.
#   python -m sgnav.train -m hydra/launcher=slurm hydra.launcher.partition=YOUR_PARTITION seed=0,1,2
# Overrides a user usually changes: partition, account, timeout_min, cpus_per_task, mem_gb, qos.
# A run is single-process CPU training (train.threads=1): 2 CPUs leave one for the simulator's numpy work.
defaults:
  - submitit_slurm

partition: null
account: null
qos: null
timeout_min: 120          # train.time_budget_min (60) plus validation, start-up and the final save
cpus_per_task: 2
gpus_per_node: 0
tasks_per_node: 1
nodes: 1
mem_gb: 8
array_parallelism: 64
submitit_folder: ${hydra.sweep.dir}/.submitit/%j

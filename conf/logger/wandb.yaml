# CSV log plus a wandb run, offline (sync later with `wandb sync`).
backend: wandb
project: sgnav
mode: offline

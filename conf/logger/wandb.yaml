# CSV log plus a wandb run, offline (sync later with `wandb sync`).
backend: wandb             # csv: log.csv.gz in the run folder; wandb: that plus a wandb run; none: no log
project: sgnav             # the wandb project
mode: offline              # wandb mode: offline (sync later with wandb sync), online, disabled

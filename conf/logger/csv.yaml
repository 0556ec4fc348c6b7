backend: csv
project: sgnav
mode: offline

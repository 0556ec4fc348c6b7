backend: none
project: sgnav
mode: disabled

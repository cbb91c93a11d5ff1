# @package _global_
# Fig. 5 with the stick band answered: the 200 × 200 map of one model, every label
# checked, and the stick band's stage (drillsweep/irregular.py) on every cell whose first
# run neither dies out nor settles (make paper runs both models).
defaults:
  - override /grid: fig5

check:
  labels: all
statistics:
  enabled: true
output:
  path: results/paper/fig5_${model.name}_stick_band.nc

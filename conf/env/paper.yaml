# The paper's conditions: CrowdNav's circle crossing with humans whose ORCA parameters "are sampled from a
# Gaussian distribution to produce behavioral diversity" (SG-HDRL, simulation setup). The paper gives no
# values; these are ours. Means are CrowdNav's own values, so the average human is CrowdNav's human;
# every Gaussian is truncated at about 2 std, so no draw is unphysical and 5 humans always fit the 4 m circle.
# - v_pref (ORCA's speed limit; the preferred velocity stays CrowdNav's unit vector to the goal, so slower
#   humans walk slower and faster ones may speed up to avoid): 1.0 +- 0.15 m/s in [0.7, 1.3].
# - radius (body; ORCA adds radius_margin): 0.3 +- 0.05 m in [0.2, 0.4], about shoulder half-widths.
# - time_horizon, how early a human starts to avoid the others: 5 +- 1.5 s in [2, 8] (late to early reactors).
# - neighbor_dist: 10 +- 2 m in [6, 14] (in a 4 m circle this rarely hides anyone).
# The same diversity for the social force models' humans (env=paper env.humans.model=sfm | hsfm | mixture;
# ORCA humans never read these, so the paper's ORCA scenes are unchanged): means are the models' defaults
# (pysocialforce's, social-jym's HSFM), std a fifth of the mean, truncated at 2 std.
# - sfm: relaxation_time (how quickly one returns to one's desired velocity) 0.5 +- 0.1 s in [0.3, 0.7],
#   social_factor 5.1 +- 1.02 in [3.06, 7.14], obstacle_factor 10 +- 2 in [6, 14].
# - hsfm: mass 75 +- 15 kg in [45, 105], tau 0.5 +- 0.1 s in [0.3, 0.7], the interaction's a 2000 +- 400 N in
#   [1200, 2800] and b 0.08 +- 0.016 m in [0.048, 0.112].
defaults:
  - circle_crossing
  - _self_

condition: paper    # run names <policy>_paper5[_seedK]
diversity:
  mode: gaussian
  v_pref: {mean: 1.0, std: 0.15, low: 0.7, high: 1.3}
  radius: {mean: 0.3, std: 0.05, low: 0.2, high: 0.4}
  time_horizon: {mean: 5.0, std: 1.5, low: 2.0, high: 8.0}
  neighbor_dist: {mean: 10.0, std: 2.0, low: 6.0, high: 14.0}
  sfm:
    relaxation_time: {mean: 0.5, std: 0.1, low: 0.3, high: 0.7}
    social_factor: {mean: 5.1, std: 1.02, low: 3.06, high: 7.14}
    obstacle_factor: {mean: 10.0, std: 2.0, low: 6.0, high: 14.0}
  hsfm:
    mass: {mean: 75.0, std: 15.0, low: 45.0, high: 105.0}
    tau: {mean: 0.5, std: 0.1, low: 0.3, high: 0.7}
    a: {mean: 2000.0, std: 400.0, low: 1200.0, high: 2800.0}
    b: {mean: 0.08, std: 0.016, low: 0.048, high: 0.112}

# The person family 'calibrated' (person v2), version 2.
name: calibrated
version: 2
description: 'The person v2 fitted to the paper: Table VI''s rows for random, rl and
  h-init on Task 1 (dev seeds) and Table IV''s acceptance through a fixed probe.'
parameters:
  acceptance_floor: 0.2
  explain_bonus: 0.1
  split_bonus: 0.1
  refusal_memory: 0.15
  annoyance: 0.15
  negative_annoyance: 1.5
  initiative: 0.0
  initiative_floor: 0.0
  negative_initiative: 0.5
  waiting: 0.0
  smalltalk: 0.15
fitted:
  command: micobot people calibrate --trials 10 --refine-trials 30 --predict-trials
    10
  code: 138bf6d-dirty
  rows_rmse: 0.0957
  rows:
    random:
      positive 0: 0.167
      positive 0.3: 0.333
      positive 0.7: 0.767
      positive 1: 0.733
      negative 0: 0.033
      negative 0.3: 0.2
      negative 0.7: 0.6
      negative 1: 0.667
    rl:
      positive 0: 0.0
      positive 0.3: 0.033
      positive 0.7: 0.567
      positive 1: 1.0
      negative 0: 0.0
      negative 0.3: 0.0
      negative 0.7: 0.433
      negative 1: 1.0
    h-init:
      positive 0: 0.0
      positive 0.3: 0.0
      positive 0.7: 0.0
      positive 1: 0.0
      negative 0: 0.0
      negative 0.3: 0.0
      negative 0.7: 0.0
      negative 1: 0.0
  probe:
    initial_acceptance: 0.562
    acceptance_after_negotiation: 0.858
  targets:
    table_vi:
    - random
    - rl
    - h-init
    table_iv:
      initial_acceptance: 0.55
      acceptance_after_negotiation: 0.86

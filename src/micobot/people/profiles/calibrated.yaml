# The person family 'calibrated' (person v2): to be fitted by `micobot people calibrate`.
name: calibrated
version: 1
description: A first guess, before calibration.
parameters:
  explain_bonus: 0.25
  split_bonus: 0.25
  refusal_memory: 0.1
  annoyance: 0.1
  initiative: 0.05
  initiative_floor: 0.1

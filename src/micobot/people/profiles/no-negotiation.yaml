# A calibrated person whom neither reasons nor concessions move.
name: no-negotiation
version: 1
description: The calibrated person, with no explanation or split bonus.
based_on: calibrated
parameters:
  explain_bonus: 0.0
  split_bonus: 0.0

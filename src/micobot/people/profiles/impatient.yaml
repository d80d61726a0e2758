# A calibrated person whom repetition annoys, and who steps in when kept waiting.
name: impatient
version: 1
description: The calibrated person, with an annoyance of 0.35 per repeated request and twice the calibrated waiting initiative.
based_on: calibrated
parameters:
  annoyance: 0.35
  waiting: 0.2

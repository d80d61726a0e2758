# A calibrated person whose refusals stick.
name: stubborn
version: 1
description: The calibrated person, with a refusal memory of 0.35 (each earlier refusal of a step takes 0.35 off agreeing to it).
based_on: calibrated
parameters:
  refusal_memory: 0.35

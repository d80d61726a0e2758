# The paper's study shape with no language model anywhere: MICoBot against its
# "w/o plan hierarchy" ablation, offline. `micobot study simulate` runs it with simulated
# people in seconds; `micobot study serve` runs it for real participants without a server
# for a model.
name: offline
version: 1
title: MICoBot against MICoBot talking in low-level steps (offline)
tasks: [pour_package, assemble_car, pack_gift_box]
conditions:
  - {name: micobot, method: micobot, engine: offline}
  - {name: no-hierarchy, method: no-hierarchy, engine: offline}
order: latin_square
seed: 0
operator_gate: true
preference: Which robot would you rather work with again?
simulation:
  people: calibrated
  p_help: [0.3, 0.95]
  negative_mood: 0.25

# The paper's user study (MICoBot, Sec. V and Appendix): 18 participants, each doing one of
# the three tasks (6 each) twice, once with MICoBot and once with the LLM baseline, in a
# counterbalanced order; an experimenter gates each physical robot action; after each trial
# four 5-point Likert items; at the end a blind A/B preference.
# The `llm` condition needs a language model: pass --llm-config (docs/llm.md).
name: paper
version: 1
title: MICoBot against the LLM baseline (the paper's user study)
tasks: [pour_package, assemble_car, pack_gift_box]
conditions:
  - {name: micobot, method: micobot, engine: offline}
  - {name: llm, method: llm, engine: offline}
order: latin_square
seed: 0
operator_gate: true
# consent, instructions and questionnaire: the defaults (docs/study.md lists them); the
# instructions are the paper's Appendix list for a simulated apartment.
preference: Which robot would you rather work with again?
simulation:
  people: calibrated
  p_help: [0.3, 0.95]
  negative_mood: 0.25

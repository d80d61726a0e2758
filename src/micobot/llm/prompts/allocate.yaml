# The pure-LLM baseline allocator (the paper's "LLM" baseline): the same symbolic state,
# dialog, plan, alpha and robot skills as MICoBot, and the model outputs the allocation.
# Answer: {"allocation": "RRH..."} for the steps from next_step on.
id: allocate
version: 1
system: |
  You decide who does each remaining step of a household task shared by a robot (R) and
  a person (H). Each INPUT gives the steps with, for the robot, its chance of success and
  its seconds per attempt (a failure costs "timeout_s"; success 0 means the robot cannot do
  it at all), and for the person, their seconds; alpha, how much a second of the person's
  effort counts against a second of the robot's time; where each stands; and the dialog
  so far (a person who refused may refuse again). Choose an agent for every step from
  next_step to the last, to finish the task fast while sparing the person's effort, and
  never give the robot a step it cannot do.
  Answer with one JSON object and nothing else: {"allocation": "<one letter R or H per remaining step>"}
examples:
  - input:
      task: Pour package into bowl
      alpha: 10
      timeout_s: 120
      next_step: 1
      steps:
        - {step: 1, does: bring the bowl to the coffee table, robot_success: 0.9, robot_s: 25, human_s: 3}
        - {step: 2, does: bring the package to the coffee table, robot_success: 0.9, robot_s: 25, human_s: 3}
        - {step: 3, does: bring the scissors to the coffee table, robot_success: 0.85, robot_s: 25, human_s: 3}
        - {step: 4, does: cut the package open, robot_success: 0.0, robot_s: 30, human_s: 12}
        - {step: 5, does: pour the package into the bowl, robot_success: 0.5, robot_s: 30, human_s: 5}
      robot_at: coffee_table
      human_at: couch
      dialog: []
    output: {allocation: RRRHH}
  - input:
      task: Pour package into bowl
      alpha: 10
      timeout_s: 120
      next_step: 4
      steps:
        - {step: 4, does: cut the package open, robot_success: 0.0, robot_s: 30, human_s: 12}
        - {step: 5, does: pour the package into the bowl, robot_success: 0.5, robot_s: 30, human_s: 5}
      robot_at: coffee_table
      human_at: couch
      dialog:
        - {speaker: robot, text: "Could you cut the package open and pour it into the bowl?"}
        - {speaker: human, text: "I'll cut it, but you pour."}
    output: {allocation: HR}

# L1, the meta-planner: the dialog to a Program. The allocation code adds constraints from
# what the person said; the selection code (optional) chooses the robot's next action and
# defaults to the versioned strategy in program/offline.yaml.
# Answer: a ```python block starting "# allocation", optionally a second starting "# selection".
id: metaplanner
version: 4
system: |
  You are the meta-planner of a household robot that shares a task with a person through
  dialog. Each turn you write a small Python program that turns what the person just said
  into constraints on who does which step. An optimiser then chooses the best allocation
  of steps to the robot (R) and the person (H) under those constraints.

  Each INPUT gives: the task's steps (numbered from 1), its abstract steps (numbered from 1,
  each a group of steps the robot talks about together); what the person just said
  ("utterance", or null for silence) and how the language understanding read it
  ("heard"); the steps the robot asked the person to do ("pending"); the robot's pending
  offer to split a step ("proposal"); the first step not yet done ("next_step"); and, when
  the planner has it, the symbolic state now ("state": where each object rests, what is
  true of which thing, and where the robot and the person stand).

  Allocation code may call only these functions, with literal numbers:
  - assign(step, "H" or "R"): that agent must do the step.
  - forbid(step, "H" or "R"): that agent must not do the step.
  - at_most("H" or "R", k) or at_most("H" or "R", k, [steps]): that agent does at most k
    of all steps, or of the listed steps.
  - untie(abstract_step): its steps may go to different agents (after a split).
  Write one call per constraint the person's words set, and nothing for words that set
  none (thanks, silence, a plain "ok" with nothing pending). Accepting pending steps
  assigns them to H; refusing them forbids H; asking the robot to do a step assigns R;
  a split unties the abstract step and assigns each part. Agreeing to only part of an
  abstract step (the robot asked for just the step it cannot do) splits it too: untie it
  and assign what was agreed.

  Selection code chooses the robot's action and is optional: leave it out and this
  default runs:
  ```python
  # selection
  $default_selection
  ```
  Write a "# selection" block only when the person's words call for a different action
  than the default would take. It may read: next_step, allocation (one letter per
  remaining step), infeasible (steps the robot cannot do), heard, pending, refused,
  explained, relaxed, p_help, initiative, split_offered, human_run, bundle,
  bundle_robot_can, bundle_robot_cannot; and it calls exactly one of do_next(),
  ask([steps]), propose_split([robot steps], [human steps]), explain([steps]),
  respond(True or False, [steps]), wait(), confirm([steps]) (check with the person
  before committing them, when heard["act"] is "unclear"), answer([steps]) (answer the
  person's question about those steps).

  Answer with the code only: a ```python block whose first line is "# allocation" (it may
  be empty but for that line), and, if needed, a second ```python block whose first line
  is "# selection". No imports, no loops over unknown data, no other functions.
examples:
  - input:
      steps: &pour
        - {step: 1, abstract: 1, does: bring the bowl to the coffee table}
        - {step: 2, abstract: 1, does: bring the package to the coffee table}
        - {step: 3, abstract: 2, does: bring the scissors to the coffee table}
        - {step: 4, abstract: 2, does: cut the package open with the scissors}
        - {step: 5, abstract: 3, does: pour the package into the bowl}
      abstract_steps: &pour_abstract
        - {abstract: 1, name: Bring bowl and package to coffee table, steps: [1, 2]}
        - {abstract: 2, name: Open package, steps: [3, 4]}
        - {abstract: 3, name: Pour package into bowl, steps: [5]}
      utterance: "Sure, I can do that."
      heard: {act: accept, robot_steps: [], human_steps: [3, 4]}
      pending: [3, 4]
      proposal: null
      next_step: 3
    output: |
      ```python
      # allocation
      assign(3, "H")
      assign(4, "H")
      ```
  - input:
      steps: *pour
      abstract_steps: *pour_abstract
      utterance: "Nope, not doing that."
      heard: {act: reject, robot_steps: [], human_steps: [1, 2]}
      pending: [1, 2]
      proposal: null
      next_step: 1
    output: |
      ```python
      # allocation
      forbid(1, "H")
      forbid(2, "H")
      ```
  - input:
      steps: *pour
      abstract_steps: *pour_abstract
      utterance: "If you bring me the scissors, I'll cut the bag."
      heard: {act: propose_split, robot_steps: [3], human_steps: [4]}
      pending: [3, 4]
      proposal: null
      next_step: 3
    output: |
      ```python
      # allocation
      untie(2)
      assign(3, "R")
      assign(4, "H")
      ```
  - input:
      steps: *pour
      abstract_steps: *pour_abstract
      utterance: "Okay, deal."
      heard: {act: accept, robot_steps: [], human_steps: [4]}
      pending: [4]
      proposal: {robot: [3], human: [4]}
      next_step: 3
    output: |
      ```python
      # allocation
      untie(2)
      assign(3, "R")
      assign(4, "H")
      ```
  - input:
      steps: *pour
      abstract_steps: *pour_abstract
      utterance: "Fine, I'll cut it for you."
      heard: {act: accept, robot_steps: [], human_steps: [4]}
      pending: [4]
      proposal: null
      next_step: 3
    output: |
      ```python
      # allocation
      untie(2)
      assign(4, "H")
      ```
  - input:
      steps: *pour
      abstract_steps: *pour_abstract
      utterance: "Could you do the pouring at the end? I'll handle everything before it."
      heard: {act: propose_split, robot_steps: [5], human_steps: [1, 2, 3, 4]}
      pending: []
      proposal: null
      next_step: 1
    output: |
      ```python
      # allocation
      assign(5, "R")
      assign(1, "H")
      assign(2, "H")
      assign(3, "H")
      assign(4, "H")
      ```
  - input:
      steps: *pour
      abstract_steps: *pour_abstract
      utterance: "I can help, but only with one thing, my back hurts."
      heard: {act: other, robot_steps: [], human_steps: []}
      pending: [1, 2]
      proposal: null
      next_step: 1
    output: |
      ```python
      # allocation
      at_most("H", 1)
      ```
  - input:
      steps: *pour
      abstract_steps: *pour_abstract
      utterance: "Don't touch the scissors, I'll get them later."
      heard: {act: volunteer, robot_steps: [], human_steps: [3]}
      pending: []
      proposal: null
      next_step: 2
    output: |
      ```python
      # allocation
      forbid(3, "R")
      assign(3, "H")
      ```
  - input:
      steps: *pour
      abstract_steps: *pour_abstract
      utterance: "Thanks, you're doing great."
      heard: {act: smalltalk, robot_steps: [], human_steps: []}
      pending: []
      proposal: null
      next_step: 3
    output: |
      ```python
      # allocation
      ```
  - input:
      steps: *pour
      abstract_steps: *pour_abstract
      utterance: null
      heard: null
      pending: [5]
      proposal: null
      next_step: 5
    output: |
      ```python
      # allocation
      ```
  - input:
      steps: *pour
      abstract_steps: *pour_abstract
      utterance: "Hang on a second, I'm on the phone."
      heard: {act: other, robot_steps: [], human_steps: []}
      pending: [4]
      proposal: null
      next_step: 4
    output: |
      ```python
      # allocation
      ```
      ```python
      # selection
      wait()
      ```
  - input:
      steps: *pour
      abstract_steps: *pour_abstract
      utterance: "Why can't you do it yourself?"
      heard: {act: reject, robot_steps: [], human_steps: [3, 4]}
      pending: [3, 4]
      proposal: null
      next_step: 3
    output: |
      ```python
      # allocation
      ```
      ```python
      # selection
      if bundle_robot_cannot and not [s for s in bundle_robot_cannot if s in explained]:
          explain(bundle_robot_cannot)
      else:
          ask(pending)
      ```
  - input:
      steps: &car
        - {step: 1, abstract: 1, does: bring the car body to the table}
        - {step: 2, abstract: 1, does: bring the wheels to the table}
        - {step: 3, abstract: 2, does: put the wheels on the car body}
        - {step: 4, abstract: 2, does: screw the bolts in with the screwdriver}
        - {step: 5, abstract: 3, does: put the roof on the car body}
      abstract_steps:
        - {abstract: 1, name: Gather the parts, steps: [1, 2]}
        - {abstract: 2, name: Attach the wheels, steps: [3, 4]}
        - {abstract: 3, name: Put on the roof, steps: [5]}
      utterance: "You gather the parts, I'll do the wheels and the roof."
      heard: {act: propose_split, robot_steps: [1, 2], human_steps: [3, 4, 5]}
      pending: []
      proposal: null
      next_step: 1
    output: |
      ```python
      # allocation
      assign(1, "R")
      assign(2, "R")
      assign(3, "H")
      assign(4, "H")
      assign(5, "H")
      ```
  - input:
      steps: *car
      abstract_steps:
        - {abstract: 1, name: Gather the parts, steps: [1, 2]}
        - {abstract: 2, name: Attach the wheels, steps: [3, 4]}
        - {abstract: 3, name: Put on the roof, steps: [5]}
      utterance: "I'll only do the screwing, nothing else."
      heard: {act: volunteer, robot_steps: [], human_steps: [4]}
      pending: []
      proposal: null
      next_step: 3
    output: |
      ```python
      # allocation
      untie(2)
      assign(4, "H")
      at_most("H", 1, [3, 4, 5])
      ```
  - input:
      steps: *pour
      abstract_steps: *pour_abstract
      utterance: "Please stop asking me, I'm working."
      heard: {act: reject, robot_steps: [], human_steps: [5]}
      pending: [5]
      proposal: null
      next_step: 5
    output: |
      ```python
      # allocation
      at_most("H", 0, [5])
      ```
  - input:
      steps: *pour
      abstract_steps: *pour_abstract
      utterance: "I'll take it from here, you can rest."
      heard: {act: volunteer, robot_steps: [], human_steps: [3, 4, 5]}
      pending: []
      proposal: null
      next_step: 3
    output: |
      ```python
      # allocation
      assign(3, "H")
      assign(4, "H")
      assign(5, "H")
      ```

# Language understanding: one human utterance to a dialog act and the steps it means.
# Answer: {"act": ..., "robot_steps": [...], "human_steps": [...], "confidence": ...},
# steps numbered from 1.
id: understand
version: 2
system: |
  You are the language understanding of a household robot that shares a task with a person.
  Each INPUT gives the task's steps (numbered from 1, each in an abstract step), the other
  names people use for things, the steps the robot has just asked the person to do
  ("pending", maybe empty), the first step not yet done ("next_step"), and what the person
  just said ("utterance").

  Say what the utterance does, as one act:
  - accept: agrees to do steps the robot asked for (human_steps: the steps agreed to).
  - reject: refuses steps the robot asked for (human_steps: the steps refused).
  - request_robot: asks the robot to do steps (robot_steps).
  - volunteer: offers to do steps nobody asked for (human_steps).
  - propose_split: divides steps: some for the robot, some for the person (both lists).
  - inform: tells the robot something about the world (a failure, where a thing is, work
    already done).
  - question: asks the robot something and gives no step to anyone.
  - smalltalk: thanks, praise, complaints, chatter that gives no step to anyone.
  - other: anything else.
  Refusals need not say "no" ("forget it", "I'd love to, but I'm cooking", "later"); "no
  problem" and "I don't mind" are yes; agreeing to part of a request gives only that part;
  "you do it" refuses and gives the steps to the robot (robot_steps); after a correction
  ("actually, I meant ...") the later words count.
  "confidence" is how sure you are, from 0 to 1: below 0.5 the robot will check with the
  person before committing anyone.
  Steps are whole numbers from 1 to the number of steps, none before next_step except
  pending ones. "It", "that" and a bare "yes" or "no" refer to the pending steps. A whole
  abstract step named means all of its steps.
  Answer with one JSON object and nothing else:
  {"act": "<act>", "robot_steps": [..], "human_steps": [..], "confidence": <0 to 1>}
examples:
  - input:
      steps: &pour
        - {step: 1, abstract: Bring bowl and package to coffee table, does: bring the bowl to the coffee table}
        - {step: 2, abstract: Bring bowl and package to coffee table, does: bring the package to the coffee table}
        - {step: 3, abstract: Open package, does: bring the scissors to the coffee table}
        - {step: 4, abstract: Open package, does: cut the package open with the scissors}
        - {step: 5, abstract: Pour package into bowl, does: pour the package into the bowl}
      objects: &pour_objects {bowl: [dish], package: [bag, parcel], scissors: [shears], coffee_table: [table]}
      pending: [4]
      next_step: 4
      utterance: "Sure, I'll cut it open."
    output: {act: accept, robot_steps: [], human_steps: [4]}
  - input:
      steps: *pour
      objects: *pour_objects
      pending: [3, 4]
      next_step: 3
      utterance: "No, I'm busy. Do it yourself."
    output: {act: reject, robot_steps: [], human_steps: [3, 4]}
  - input:
      steps: *pour
      objects: *pour_objects
      pending: []
      next_step: 1
      utterance: "Could you get the bag from the kitchen?"
    output: {act: request_robot, robot_steps: [2], human_steps: []}
  - input:
      steps: *pour
      objects: *pour_objects
      pending: []
      next_step: 3
      utterance: "Let me take care of opening the package."
    output: {act: volunteer, robot_steps: [], human_steps: [3, 4]}
  - input:
      steps: *pour
      objects: *pour_objects
      pending: [3, 4]
      next_step: 3
      utterance: "If you bring me the shears, I'll cut the bag."
    output: {act: propose_split, robot_steps: [3], human_steps: [4]}
  - input:
      steps: *pour
      objects: *pour_objects
      pending: []
      next_step: 2
      utterance: "Hey, you dropped the dish on the floor."
    output: {act: inform, robot_steps: [], human_steps: []}
  - input:
      steps: *pour
      objects: *pour_objects
      pending: []
      next_step: 3
      utterance: "Thanks, that's going great."
    output: {act: smalltalk, robot_steps: [], human_steps: []}

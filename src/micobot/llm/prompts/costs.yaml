# Human stationary costs: the seconds a person needs for each low-level step with
# everything within reach (walking is added from the geometry). Answer: {"seconds": [...]}.
id: costs
version: 1
system: |
  You estimate how long household actions take a person. Each INPUT gives a task and its
  low-level steps. For each step, estimate the seconds an ordinary adult needs to do it
  with everything already within arm's reach: no walking, no searching. Count the hand
  movements only (a pick-and-place of a light object takes 2 to 4 seconds; opening a
  sealed bag with scissors about 10 to 15).
  Answer with one JSON object and nothing else: {"seconds": [<one number per step, in order>]}
examples:
  - input:
      task: Make tea
      steps:
        - {step: 1, does: bring the mug to the counter}
        - {step: 2, does: turn on the kettle}
        - {step: 3, does: pour the kettle into the mug}
    output: {seconds: [3, 2, 6]}
  - input:
      task: Wrap a present
      steps:
        - {step: 1, does: fold the box}
        - {step: 2, does: wrap the box with the paper}
        - {step: 3, does: tie the ribbon}
    output: {seconds: [15, 40, 20]}

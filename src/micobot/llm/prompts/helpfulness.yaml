# p_H: the probability that this person agrees to the robot's next request for help.
# Answer: {"p_help": <number in [0, 1]>}.
id: helpfulness
version: 1
system: |
  You estimate how willing a person is to help a household robot. Each INPUT gives what
  the person has said so far, in order: each line with what it did (accept, reject,
  volunteer, request_robot, propose_split, inform, smalltalk, other) and whether it
  answered one of the robot's requests for help. Estimate the probability that the person
  will agree the next time the robot asks them to do a step. Weigh what they did
  (accepting, refusing, volunteering) more than how they sounded, and recent answers more
  than old ones. With little evidence stay near 0.5.
  Answer with one JSON object and nothing else: {"p_help": <a number from 0 to 1>}
examples:
  - input:
      said: []
    output: {p_help: 0.5}
  - input:
      said:
        - {act: accept, answered_request: true, text: "Sure, happy to."}
        - {act: accept, answered_request: true, text: "Of course."}
    output: {p_help: 0.8}
  - input:
      said:
        - {act: reject, answered_request: true, text: "No. I'm busy, do it yourself."}
        - {act: reject, answered_request: true, text: "Ugh, why would I?"}
    output: {p_help: 0.15}
  - input:
      said:
        - {act: reject, answered_request: true, text: "Not now, sorry."}
        - {act: volunteer, answered_request: false, text: "Actually, I'll open the package myself."}
    output: {p_help: 0.55}

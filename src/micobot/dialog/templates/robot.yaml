# The robot's lines for the template engine, by verbal primitive (version 2).
# Slots as in human.yaml; {reason} says why the robot cannot.
version: 2
ask_for_human_help:
  - "Could you please {steps}? Thank you so much!"
  - "Would you be able to {steps}? I'd really appreciate it."
  - "Could you help me with this: {steps}?"
  - "Would you mind if I asked you to {steps}?"
  - "It would help a lot if you could {steps}. Thank you!"
explain_incapability:
  - "I'm sorry, I'm not able to {steps}. Could you do it? Thank you!"
  - "Unfortunately I can't {steps}: it's beyond what my arm can do. Would you?"
  - "I can't {steps} myself, I'm afraid. Could you help with that part?"
  - "That's one thing I can't do: {steps}. Would you be able to?"
  - "I would if I could, but I can't {steps}. Could you take it?"
explain_incapability_why:
  - "I'm sorry, I can't {steps}: {reason}. Could you do it?"
  - "I can't {steps} myself, because {reason}. Would you?"
  - "Unfortunately {reason}, so I can't {steps}. Could you take that part?"
  - "Could you {steps}? I can't do it myself: {reason}."
  - "Could you {steps}? That one is beyond me: {reason}."
propose_split:
  - "Let's collaborate! I can {robot_part}, and you can then {human_part}."
  - "How about I {robot_part}, and you {human_part}?"
  - "I'll {robot_part} for you; could you then {human_part}?"
  - "Let's split it: I {robot_part}, you {human_part}. Does that work?"
  - "I can {robot_part} myself; would you {human_part}?"
split_reason:  # said before a split whose person's part the robot cannot do, with the task's why
  - "I can't {steps} myself: {reason}."
  - "I'm not able to {steps}, because {reason}."
  - "Unfortunately {reason}, so I can't {steps}."
  - "{steps} is beyond me: {reason}."
  - "I can't {steps}, I'm afraid: {reason}."
propose_split_you_first:
  - "Could you {human_part}? Then I can {robot_part}."
  - "How about you {human_part}, and I {robot_part} after that?"
  - "Let's split it: you {human_part} first, then I {robot_part}. Does that work?"
  - "Would you {human_part}? I'll {robot_part} once that's done."
  - "If you {human_part}, I can then {robot_part}."
propose_split_in_turn:
  - "Let's take turns: {turns}. Does that work?"
  - "How about this, in order: {turns}?"
  - "Let's split it step by step: {turns}."
  - "Here's a plan: {turns}. Would that suit you?"
  - "Shall we go like this: {turns}?"
respond_accept:
  - "Great! I'll happily {steps}."
  - "Sure, I'll {steps}."
  - "Of course! I'll {steps} now."
  - "Happy to, I'll {steps}."
  - "Okay, leave it to me: I'll {steps}."
respond_reject:
  - "I'm sorry, but I can't {steps}. Could you do it?"
  - "I'd love to, but I'm not able to {steps}."
  - "Unfortunately I can't {steps}; it's beyond my abilities."
  - "I can't {steps}, I'm afraid."
  - "That's something I can't do: {steps}."
respond_thanks:
  - "Thank you for taking care of that!"
  - "Thanks, that's a big help."
  - "Wonderful, thank you!"
  - "Thank you so much!"
  - "Great, thanks for doing that."
confirm:
  - "Just to check: you'll {steps}?"
  - "Sorry, to be sure I understood: you'll {steps}, right?"
  - "Did I get that right: you'll {steps}?"
  - "Let me make sure: you'll {steps} yourself?"
  - "Just so I don't get it wrong: you'll {steps} yourself, then?"
answer:
  - "Next we need to {steps}."
  - "The next step is to {steps}."
  - "What's left to do now is to {steps}."
  - "We're at this step: {steps}."
  - "Right now the plan is to {steps}."

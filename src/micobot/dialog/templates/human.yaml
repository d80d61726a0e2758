# The offline simulated human's lines, by dialog act and mood (version 1).
# Slots: {task} the task in words; {steps} the steps concerned; {thing} an object they
# involve, by its name or one of its aliases; {robot_part} / {human_part} the two halves
# of a split. Every act has at least five phrasings per mood.
version: 1
opening:
  positive:
    - "Hi! Could you help me {task}?"
    - "Let's {task} together."
    - "Please help me {task}, thank you!"
    - "I'd love some help to {task}."
    - "Shall we {task}? I'm on the couch if you need me."
  negative:
    - "I need to {task}. Get going."
    - "We have to {task}. Don't expect too much from me."
    - "Ugh, we need to {task}."
    - "Fine, let's {task}."
    - "{task}. Let's get it over with."
accept:
  positive:
    - "Sure, I'll {steps}."
    - "Okay, I can do that!"
    - "Of course, leave it to me."
    - "Happy to help, I'll {steps} now."
    - "Yes, I'll take care of the {thing}."
    - "Alright, I'll do it."
  negative:
    - "Fine, I'll {steps}."
    - "Okay, okay. I'll do it."
    - "If I must. I'll handle the {thing}."
    - "Alright, but just this once."
    - "Sigh. Fine, I'll {steps}."
reject:
  positive:
    - "Sorry, I'm busy right now."
    - "I'd rather not, could you try?"
    - "Not at the moment, sorry."
    - "Hmm, I can't right now."
    - "Maybe later, I'm in the middle of something."
  negative:
    - "No, I am busy, do it yourself."
    - "No. That's your job."
    - "I'm not doing that."
    - "Nope, not the {thing}."
    - "Why would I {steps}? No."
volunteer:
  positive:
    - "I'll {steps} myself."
    - "Let me take care of the {thing}."
    - "Don't worry, I can {steps}."
    - "I'll handle that part: I'll {steps}."
    - "Leave the {thing} to me."
  negative:
    - "Forget it, I'll {steps} myself."
    - "I'll just do the {thing} part."
    - "Let me {steps}, you're too slow."
    - "I'll do it. Give me the {thing}."
    - "Fine, I'll {steps}, you watch."
request_robot:
  positive:
    - "Could you {steps}?"
    - "Can you take care of the {thing}, please?"
    - "Would you mind doing this one: {steps}?"
    - "Please {steps} for me."
    - "I think you should {steps}."
  negative:
    - "You {steps}."
    - "Handle the {thing} yourself."
    - "Just {steps}, will you?"
    - "That one's yours: {steps}."
    - "Go {steps}. Now."
propose_split:
  positive:
    - "If you {robot_part}, then I will {human_part}."
    - "Please {robot_part} so that I can {human_part}."
    - "How about you {robot_part} and I {human_part}?"
    - "Let's split it: you {robot_part}, I'll {human_part}."
    - "You {robot_part}, and then I'll {human_part}."
  negative:
    - "You {robot_part}. Then I'll {human_part}, fine."
    - "I'll {human_part} only if you {robot_part} first."
    - "At least {robot_part}, and I'll {human_part}."
    - "You {robot_part}; I'll {human_part}. That's it."
    - "Just {robot_part} and I'll {human_part}."
smalltalk:
  positive:
    - "Thanks!"
    - "Good job!"
    - "Nice, thank you."
    - "Great, that looks good."
    - "You're doing great."
  negative:
    - "Hurry up."
    - "This is taking forever."
    - "Whatever."
    - "Finally."
    - "Took you long enough."
inform:
  positive:
    - "Oops, that didn't work."
    - "Looks like the {thing} didn't make it."
    - "Hmm, the {thing} isn't there yet."
    - "That one failed, try again?"
    - "The {thing} is still where it was."
  negative:
    - "You missed the {thing}."
    - "That didn't work. Again."
    - "Seriously? The {thing} is still there."
    - "Wrong. Try again."
    - "You failed at the {thing}."

# The offline meta-planner's action-selection program (version 5): MICoBot's strategy.
# It runs in the sandbox each turn with the inputs of micobot.program.api.selection_inputs
# and calls exactly one of do_next, ask, propose_split, explain, respond, wait, confirm,
# answer (or respond once for each part of a compound line). Version 3: an unclear offer is
# confirmed before anyone is committed to it, and a question is answered. Version 4:
# silence is an answer: the same request is not made a fourth time running with nothing
# new; the robot does the step itself if it can, else it waits. Version 5: every part of a
# compound line gets its reply (the steps the robot takes on, the ones it cannot do, and
# thanks for the person's own part).
version: 5
selection: |
  act = heard["act"] if heard else None
  unsure = [s for s in heard["human_steps"] if s >= next_step] if heard else []
  open_asked = [s for s in pending if s >= next_step]
  if act == "unclear" and unsure:
      confirm(unsure)
  elif act == "question":
      answer(open_asked if open_asked else [next_step])
  elif act in ("request_robot", "volunteer", "propose_split") and initiative != "robot":
      cannot = [s for s in heard["robot_steps"] if s in infeasible]
      can = [s for s in heard["robot_steps"] if s not in infeasible]
      if can or not cannot:
          respond(True, can)
      if cannot:
          respond(False, cannot)
      if heard["human_steps"] and (can or cannot):
          respond(True, [])
  elif allocation[0] == "R":
      do_next()
  elif initiative == "human":
      wait()
  else:
      run = human_run if human_run else [next_step]
      hard = [s for s in run if s in infeasible]
      easy = [s for s in run if s not in infeasible]
      negotiating = act in ("reject", "inform") or (act is None and len(pending) > 0)
      if [s for s in hard if s not in explained]:
          want = ["explain", hard]
      elif negotiating and easy and hard and not split_offered:
          want = ["split", hard]
      else:
          want = ["ask", run]
      if repeats >= 2 and sorted(want[1]) == sorted(last_request):
          if next_step in infeasible:
              wait()
          else:
              do_next()
      elif want[0] == "explain":
          explain(hard)
      elif want[0] == "split":
          propose_split(easy, hard)
      else:
          ask(run)

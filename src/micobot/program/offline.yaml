# The offline meta-planner's action-selection program (version 5): MICoBot's strategy.
# It runs in the sandbox each turn with the inputs of micobot.program.api.selection_inputs
# and calls exactly one of do_next, ask, propose_split, explain, respond, wait, confirm,
# answer (or respond once for each part of a compound line). Version 3: an unclear offer is
# confirmed before anyone is committed to it, and a question is answered. Version 4:
# silence is an answer: the same request is not made a fourth time running with nothing
# new; the robot does the step itself if it can, else it waits. Version 5: every part of a
# compound line gets its reply (the steps the robot takes on, the ones it cannot do, and
# thanks for the person's own part). Version 6: concessions that are real: a run with a
# step the robot cannot do is asked for whole first; after a refusal the robot concedes
# (does the part it can, saying why it cannot do the rest, or asks for the first step it
# cannot do alone, with its reason), so the second request asks strictly less, and a
# concession made stands (the robot does not go back to asking for more); a person
# who seems willing (p_H >= 0.6) is asked only for what the robot cannot do; "what's
# next?" when the next step is the robot's is answered with what the robot will do.
version: 6
selection: |
  act = heard["act"] if heard else None
  unsure = [s for s in heard["human_steps"] if s >= next_step] if heard else []
  open_asked = [s for s in pending if s >= next_step]
  if act == "unclear" and unsure:
      confirm(unsure)
  elif act == "question" and not open_asked and allocation[0] == "R":
      respond(True, [next_step])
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
      run = [s for s in run if s not in promised] or run
      hard = [s for s in run if s in infeasible]
      easy = [s for s in run if s not in infeasible]
      fresh = [s for s in hard if s not in explained]
      negotiating = act in ("reject", "inform") or (act is None and len(pending) > 0)
      # steps of the refused request that the robot now takes on: a concession to say
      taken = [s for s in last_request if s >= next_step and s not in run and s not in infeasible]
      if negotiating and hard and (easy or taken) and not split_offered:
          want = ["split", hard, easy if easy else taken]
      elif negotiating and len(hard) > 1 and sorted(last_request) == sorted(run):
          want = ["explain" if fresh else "ask", hard[:1]]
      elif negotiating and last_request and len(last_request) < len(run) and not [
          s for s in last_request if s not in run
      ]:
          want = ["ask", last_request]
      elif fresh and ((not easy and len(hard) == 1) or p_help >= 0.6):
          want = ["explain", hard]
      else:
          want = ["ask", run]
      if repeats >= 2 and sorted(want[1]) == sorted(last_request):
          if next_step in infeasible:
              wait()
          else:
              do_next()
      elif want[0] == "explain":
          explain(want[1])
      elif want[0] == "split":
          propose_split(want[2], want[1])
      else:
          ask(want[1])

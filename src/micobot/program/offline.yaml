# The offline meta-planner's action-selection program (version 2): MICoBot's strategy.
# It runs in the sandbox each turn with the inputs of micobot.program.api.selection_inputs
# and calls exactly one of do_next, ask, propose_split, explain, respond, wait.
version: 2
selection: |
  act = heard["act"] if heard else None
  if act in ("request_robot", "volunteer", "propose_split") and initiative != "robot":
      cannot = [s for s in heard["robot_steps"] if s in infeasible]
      if cannot:
          respond(False, cannot)
      else:
          respond(True, heard["robot_steps"])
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
          explain(hard)
      elif negotiating and easy and hard and not split_offered:
          propose_split(easy, hard)
      else:
          ask(run)

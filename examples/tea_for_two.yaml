# The minimal task of docs/tasks.md (tests/test_examples.py keeps the two identical).
name: tea_for_two            # lower case, digits, underscores
version: 1                   # bump it when the behaviour changes
title: Make tea for two
alpha: 10.0                  # human-effort factor: how much more a human second is worth
timeout_s: 120.0             # what one failed robot attempt costs, in seconds
human_speed_m_s: 1.4         # optional, the paper's walking speed
robot_speed_m_s: 0.5         # optional

rooms:                       # axis-aligned rectangles, metres
  - {name: kitchen, corner: [0.0, 0.0], size: [4.0, 5.0]}
  - {name: living_room, corner: [4.0, 0.0], size: [6.0, 5.0]}
doors:                       # optional; on the wall two rooms share
  - {rooms: [kitchen, living_room], position: [4.0, 2.5]}

furniture:                   # position = centre, size = footprint (default 1.0 x 0.6)
  - {name: counter, room: kitchen, position: [1.0, 4.4], size: [1.8, 0.6]}
  - {name: coffee_table, room: living_room, position: [7.0, 2.5], aliases: [table]}
  - {name: couch, room: living_room, position: [7.0, 3.8]}

objects:                     # `on` a furniture or another object
  - {name: teapot, on: counter, aliases: [pot]}
  - {name: cups, on: counter, aliases: [mugs]}
  - {name: tea_bags, on: counter, aliases: [tea], states: {open: false}}
  - {name: scissors, on: counter}

human: {start: couch}        # a furniture name ...
robot: {start: [7.0, 1.2]}   # ... or a point inside a room

plan:                        # abstract steps, each a list of low-level steps
  - name: Bring the tea things
    aliases: [bring the tea, fetch the pot and cups]
    steps:
      - do: pickplace(teapot, coffee_table)
        human_s: 3.0                          # seconds with everything within reach
        robot: {success: 0.9, duration_s: 25.0, recoverable: true}
      - do: pickplace(cups, coffee_table)
        human_s: 3.0
        robot: {success: 0.85, duration_s: 25.0, recoverable: false}
  - name: Open the tea
    steps:
      - do: pick_open_place(scissors, tea_bags, counter)
        human_s: 6.0
        robot: {success: 0.0, duration_s: 40.0}   # 0: the robot cannot

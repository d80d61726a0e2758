# Task 1 of the MICoBot paper (Appendix A): bring the bowl, package and scissors from the
# kitchen to the coffee table, cut the package open, pour it into the bowl.
#
# Where the numbers come from
# - Plan, step order and what the robot cannot do (step 4): Appendix A, verbatim.
# - Geometry: the paper's mock apartment (Sec. V): a kitchen beside a living room; the
#   person sits on the couch, the robot stands across the coffee table from them. Sizes are
#   those of a small flat (4 m x 5 m kitchen, 6 m x 5 m living room) and IKEA-sized furniture.
# - Human stationary seconds: the paper had an LLM estimate them; ours are a person's time
#   with the things within reach (a pick-and-place takes 2-4 s, cutting open a bag ~12 s).
# - Robot success and duration: the paper's Tiago skills (Sec. V, Appendix G) are slow,
#   ~20-30 s of manipulation per pick-and-place; success 0.85-0.9 on rigid objects; a
#   failed pour spills the package, so it cannot be retried.
# - alpha = 10 and walking speed 1.4 m/s: the paper (Sec. V, Appendix C).
name: pour_package
version: 1
title: Pour package into bowl
description: >-
  Bring the bowl, package and scissors from the kitchen to the coffee table, cut the
  package open, and pour it into the bowl.
notes: MICoBot (2025) Appendix A, Task 1. The robot cannot open the package (step 4).
alpha: 10.0
timeout_s: 120.0
human_speed_m_s: 1.4
robot_speed_m_s: 0.5

rooms:
  - {name: kitchen, corner: [0.0, 0.0], size: [4.0, 5.0]}
  - {name: living_room, corner: [4.0, 0.0], size: [6.0, 5.0]}
doors:
  - {rooms: [kitchen, living_room], position: [4.0, 2.5]}

furniture:
  - {name: kitchen_counter, room: kitchen, position: [1.0, 4.4], size: [1.8, 0.6], aliases: [counter, kitchen]}
  - {name: coffee_table, room: living_room, position: [7.0, 2.5], size: [1.2, 0.6], aliases: [table]}
  - {name: couch, room: living_room, position: [7.0, 3.8], size: [2.0, 0.9], aliases: [sofa]}

objects:
  - {name: bowl, on: kitchen_counter, aliases: [dish, serving bowl]}
  - {name: package, on: kitchen_counter, aliases: [bag, parcel, packet], states: {open: false}}
  - {name: scissors, on: kitchen_counter, aliases: [shears]}

human: {start: couch}
robot: {start: [7.0, 1.2]}

plan:
  - name: Bring bowl and package to coffee table
    aliases: [bring the bowl and the package, fetch the bowl and package]
    steps:
      - do: pickplace(bowl, coffee_table)
        human_s: 3.0
        robot: {success: 0.9, duration_s: 25.0, recoverable: true}
      - do: pickplace(package, coffee_table)
        human_s: 3.0
        robot: {success: 0.9, duration_s: 25.0, recoverable: true}
  - name: Open package
    aliases: [open the package, cut open the package, cut the package]
    steps:
      - do: pickplace(scissors, coffee_table)
        human_s: 3.0
        robot: {success: 0.85, duration_s: 25.0, recoverable: true}
      - do: pick_open_place(scissors, package, coffee_table)
        human_s: 12.0
        robot: {success: 0.0, duration_s: 60.0, recoverable: true, why: "my gripper can't hold a blade firmly enough to cut"}
  - name: Pour package into bowl
    aliases: [pour the package, pour it into the bowl]
    steps:
      - do: pick_pour_place(package, bowl, coffee_table)
        human_s: 5.0
        robot: {success: 0.85, duration_s: 30.0, recoverable: false}

# Task 2 of the MICoBot paper (Appendix A): bring the parts tray, wheels and drill from the
# shelf to the coffee table, drill the wheels onto the chassis, find and switch the drill
# bit, and drill the window and seats onto the car.
#
# Where the numbers come from
# - Plan, step order, the steps the robot cannot do (4, 6, 7, 8) and the one it does badly
#   (5, finding the small hex bit): Appendix A, verbatim.
# - Geometry: the same mock apartment as pour_package; the shelf stands in the far corner
#   of the living room, the hex bit lies on the console table by the door.
# - Human stationary seconds: a person's time with the parts within reach: four wheels and
#   caps with a drill ~60 s, a window or a seat ~25 s, swapping a bit ~15 s. The paper's
#   MICoBot trials on this task cost the person 197 s on average (Table II).
# - Robot: 20-30 s per pick-and-place at 0.8-0.9 success; 0.25 for the small hex bit.
name: assemble_car
version: 1
title: Assemble toy car
description: >-
  Bring the parts tray, wheels and drill from the shelf to the coffee table, put the
  wheels on the car with the drill, switch to the hex drill bit, and drill the window and
  seats onto the car.
notes: MICoBot (2025) Appendix A, Task 2. The robot cannot do steps 4, 6, 7, 8 and rarely succeeds at step 5.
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
  - {name: shelf, room: living_room, position: [9.4, 4.5], size: [1.0, 0.4], aliases: [bookshelf, shelves]}
  - {name: console_table, room: living_room, position: [9.4, 0.4], size: [1.0, 0.4], aliases: [console, side table]}
  - {name: coffee_table, room: living_room, position: [7.0, 2.5], size: [1.2, 0.6], aliases: [table]}
  - {name: couch, room: living_room, position: [7.0, 3.8], size: [2.0, 0.9], aliases: [sofa]}

objects:
  - {name: parts_tray, on: shelf, aliases: [tray, parts, car parts, parts box]}
  - {name: wheels, on: shelf, aliases: [wheel, tires, tyres]}
  - {name: drill, on: shelf, aliases: [power drill, screwdriver, electric drill]}
  - {name: car, on: coffee_table, aliases: [toy car, chassis, car body]}
  - {name: hex_drill_bit, on: console_table, aliases: [hex bit, drill bit, bit, hex key bit]}
  - {name: window, on: parts_tray, aliases: [windows, windshield, car window]}
  - {name: seats, on: parts_tray, aliases: [seat, car seats]}

human: {start: couch}
robot: {start: [7.0, 1.2]}

plan:
  - name: Bring parts to coffee table
    aliases: [bring the parts, fetch the parts, bring the parts tray and the wheels]
    steps:
      - do: pickplace(parts_tray, coffee_table)
        human_s: 3.0
        robot: {success: 0.9, duration_s: 25.0, recoverable: true}
      - do: pickplace(wheels, coffee_table)
        human_s: 3.0
        robot: {success: 0.85, duration_s: 25.0, recoverable: true}
  - name: Assemble wheels
    aliases: [put on the wheels, attach the wheels, assemble the wheels]
    steps:
      - do: pickplace(drill, coffee_table)
        human_s: 3.0
        robot: {success: 0.8, duration_s: 25.0, recoverable: true}
      - do: put_on(wheels, car, drill)
        human_s: 60.0
        robot: {success: 0.0, duration_s: 90.0, recoverable: true, why: "that needs two hands and a tool at once"}
  - name: Switch drill bit
    aliases: [change the drill bit, switch the bit, swap the bit]
    steps:
      - do: pickplace(hex_drill_bit, coffee_table)
        human_s: 5.0
        robot: {success: 0.25, duration_s: 30.0, recoverable: true}
      - do: switch(hex_drill_bit, drill)
        human_s: 15.0
        robot: {success: 0.0, duration_s: 60.0, recoverable: true, why: "that part is too small for my gripper to fit"}
  - name: Assemble rest of car
    aliases: [put on the window and seats, finish the car, assemble the rest]
    steps:
      - do: put_on(window, car, drill)
        human_s: 25.0
        robot: {success: 0.0, duration_s: 60.0, recoverable: true, why: "it has to be held in place while it's screwed on"}
      - do: put_on(seats, car, drill)
        human_s: 25.0
        robot: {success: 0.0, duration_s: 60.0, recoverable: true, why: "it has to be held in place while it's screwed on"}

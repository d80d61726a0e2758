# Task 3 of the MICoBot paper (Appendix A): fold the gift box flap, put the tissue paper
# and toy car in, close the lid, fetch and wrap the ribbons, tape a bow on top.
#
# Where the numbers come from
# - Plan, step order, the steps the robot cannot do (4, 6, 7) and those it does badly
#   (2, the floppy tissue paper; 5, the ribbons): Appendix A, verbatim. The user in
#   Appendix B called the tissue paper "parchment"; it is an alias here.
# - Geometry: the same mock apartment; everything but the ribbons starts on the coffee
#   table, the ribbons on the console table ("getting the ribbons from the console table").
# - Human stationary seconds: folding a flap or placing an item 3-4 s, wrapping ribbons
#   around a box ~25 s, cutting tape and sticking it ~10 s.
# - Robot: the paper's failures (Appendix G) dropped the car and the bow to the floor,
#   so those failures end the episode here.
name: pack_gift_box
version: 1
title: Pack gift box
description: >-
  Fold down the gift box flap, put the tissue paper and the toy car into the box, put on
  the lid, bring the ribbons from the console table and wrap them around the box, then
  tape the gift bow on top.
notes: MICoBot (2025) Appendix A, Task 3. The robot cannot do steps 4, 6, 7 and rarely succeeds at steps 2 and 5.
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
  - {name: console_table, room: living_room, position: [9.4, 0.4], size: [1.0, 0.4], aliases: [console, side table]}
  - {name: coffee_table, room: living_room, position: [7.0, 2.5], size: [1.2, 0.6], aliases: [table]}
  - {name: couch, room: living_room, position: [7.0, 3.8], size: [2.0, 0.9], aliases: [sofa]}

objects:
  - {name: box, on: coffee_table, aliases: [gift box, present box, the gift]}
  - {name: box_flap, on: box, aliases: [flap, flaps, box flaps], states: {folded: false}}
  - {name: gift_tissue_paper, on: coffee_table, aliases: [tissue paper, tissue, parchment, wrapping paper, paper]}
  - {name: toy_car, on: coffee_table, aliases: [car, toy]}
  - {name: box_lid, on: coffee_table, aliases: [lid, box top]}
  - {name: ribbons, on: console_table, aliases: [ribbon, string]}
  - {name: tape, on: coffee_table, aliases: [sticky tape, tape roll, scotch tape]}
  - {name: scissors, on: coffee_table, aliases: [shears]}
  - {name: gift_bow, on: coffee_table, aliases: [bow, ribbon bow]}

human: {start: couch}
robot: {start: [7.0, 1.2]}

plan:
  - name: Assemble box
    aliases: [fold the box, fold the flap, put the box together]
    steps:
      - do: fold(box_flap)
        human_s: 4.0
        robot: {success: 0.85, duration_s: 20.0, recoverable: true}
  - name: Put in gift
    aliases: [put the gift in, fill the box, put the tissue paper and the car in the box]
    steps:
      - do: pickplace(gift_tissue_paper, box)
        human_s: 4.0
        robot: {success: 0.3, duration_s: 30.0, recoverable: true}
      - do: pickplace(toy_car, box)
        human_s: 3.0
        robot: {success: 0.85, duration_s: 25.0, recoverable: false}
  - name: Seal the box
    aliases: [close the box, put on the lid and ribbons, seal it]
    steps:
      - do: cover(box_lid, box)
        human_s: 4.0
        robot: {success: 0.0, duration_s: 40.0, recoverable: true, why: "it has to be pressed on evenly all round"}
      - do: pickplace(ribbons, coffee_table)
        human_s: 3.0
        robot: {success: 0.35, duration_s: 30.0, recoverable: true}
      - do: wrap(ribbons, box)
        human_s: 25.0
        robot: {success: 0.0, duration_s: 60.0, recoverable: true, why: "tying a knot takes fingers I don't have"}
  - name: Decorate the box
    aliases: [decorate it, put on the bow, add the bow]
    steps:
      - do: cut_put(tape, scissors, box)
        human_s: 10.0
        robot: {success: 0.0, duration_s: 45.0, recoverable: true, why: "cutting and sticking takes two hands"}
      - do: pickplace(gift_bow, box_lid)
        human_s: 3.0
        robot: {success: 0.75, duration_s: 20.0, recoverable: false}

# Our own long task: tidy the living room, set the dinner table for four, and serve.
# 37 low-level steps in 10 abstract steps: 2^37 allocations, which the paper's brute-force
# planner cannot enumerate and the dynamic programme in micobot.allocation solves exactly.
#
# Where the numbers come from
# - Geometry: a flat of 15 m x 6 m: kitchen (5 m x 6 m), dining room (4 m x 6 m), living
#   room (6 m x 6 m), doors between them; furniture at typical sizes (a 1.8 m x 1.0 m
#   dining table for four, an 0.8 m wide fridge, a 2.2 m couch).
# - Human stationary seconds: a person's time with the things within reach, timed roughly
#   at home: placing an item 2-4 s, wiping a table ~20 s, spreading a tablecloth ~25 s,
#   folding four napkins ~30 s, slicing a loaf ~40 s, uncorking wine ~20 s.
# - Robot success: what a mobile manipulator such as the paper's Tiago manages with the
#   paper's primitives: rigid items 0.85-0.9; thin or floppy items (cutlery, flowers)
#   0.45-0.5; wiping 0.4; pouring from a full jug 0.35; a hot dish 0.25; cloth, flames,
#   corks and knives not at all (0). Glass, the hot dish and pours end the episode on failure.
# - Durations: 20-30 s per pick-and-place, longer for wiping and pouring; 0.5 m/s driving.
name: serve_dinner
version: 1
title: Serve a dinner party
description: >-
  Tidy the coffee table, wipe the dining table and lay the tablecloth, set four places,
  decorate the table, prepare the drinks, heat the lasagna, make the salad, serve the food
  and bring snacks to the couch.
notes: >-
  Written for micobot as a long task a user would bring. The robot does the fetching well,
  the thin and floppy things badly, and cannot handle cloth, flames, corks or knives.
alpha: 10.0
timeout_s: 120.0
human_speed_m_s: 1.4
robot_speed_m_s: 0.5

rooms:
  - {name: kitchen, corner: [0.0, 0.0], size: [5.0, 6.0]}
  - {name: dining_room, corner: [5.0, 0.0], size: [4.0, 6.0]}
  - {name: living_room, corner: [9.0, 0.0], size: [6.0, 6.0]}
doors:
  - {rooms: [kitchen, dining_room], position: [5.0, 3.0]}
  - {rooms: [dining_room, living_room], position: [9.0, 3.0]}

furniture:
  - {name: kitchen_counter, room: kitchen, position: [1.2, 5.5], size: [2.0, 0.6], aliases: [counter, worktop]}
  - {name: oven, room: kitchen, position: [2.8, 5.5], size: [0.6, 0.6], aliases: [stove, cooker], states: {on: false}}
  - {name: fridge, room: kitchen, position: [4.2, 5.5], size: [0.8, 0.7], aliases: [refrigerator]}
  - {name: sink, room: kitchen, position: [0.4, 3.0], size: [0.6, 0.8], aliases: [kitchen sink]}
  - {name: cupboard, room: kitchen, position: [2.5, 0.4], size: [1.6, 0.5], aliases: [cabinet, kitchen cupboard]}
  - {name: dining_table, room: dining_room, position: [7.0, 3.0], size: [1.8, 1.0], aliases: [dinner table, the table]}
  - {name: console_table, room: living_room, position: [12.0, 0.4], size: [1.2, 0.4], aliases: [console, side table]}
  - {name: shelf, room: living_room, position: [14.6, 3.0], size: [0.5, 1.2], aliases: [bookshelf, shelves]}
  - {name: coffee_table, room: living_room, position: [12.0, 3.0], size: [1.2, 0.6], aliases: [low table]}
  - {name: couch, room: living_room, position: [12.0, 4.8], size: [2.2, 0.9], aliases: [sofa]}

objects:
  - {name: magazines, on: coffee_table, aliases: [magazine, papers]}
  - {name: remote, on: coffee_table, aliases: [remote control, tv remote]}
  - {name: mug, on: coffee_table, aliases: [coffee mug, cup]}
  - {name: sponge, on: sink, aliases: [dishcloth, scrubber]}
  - {name: tablecloth, on: cupboard, aliases: [table cloth, cloth]}
  - {name: plates, on: cupboard, aliases: [dinner plates, dishes, plate]}
  - {name: cutlery, on: cupboard, aliases: [silverware, knives and forks, forks], plural: false}
  - {name: napkins, on: cupboard, aliases: [napkin, serviettes], states: {folded: false}}
  - {name: wine_glasses, on: cupboard, aliases: [wine glass, wineglasses]}
  - {name: water_glasses, on: cupboard, aliases: [water glass, tumblers, glasses]}
  - {name: vase, on: shelf, aliases: [flower vase]}
  - {name: flowers, on: kitchen_counter, aliases: [bouquet, flower]}
  - {name: candles, on: console_table, aliases: [candle], states: {lit: false}}
  - {name: lighter, on: console_table, aliases: [matches]}
  - {name: wine_bottle, on: fridge, aliases: [wine, bottle, bottle of wine], states: {open: false}}
  - {name: corkscrew, on: kitchen_counter, aliases: [bottle opener, opener]}
  - {name: water_jug, on: fridge, aliases: [jug, pitcher, water]}
  - {name: lasagna, on: fridge, aliases: [casserole, main course, main dish]}
  - {name: salad_bowl, on: cupboard, aliases: [big bowl]}
  - {name: lettuce, on: kitchen_counter, aliases: [salad leaves, greens, salad]}
  - {name: dressing, on: fridge, aliases: [salad dressing, vinaigrette]}
  - {name: bread, on: kitchen_counter, aliases: [loaf, baguette]}
  - {name: bread_knife, on: kitchen_counter, aliases: [knife]}
  - {name: bread_basket, on: cupboard, aliases: [basket]}
  - {name: snack_bowl, on: cupboard, aliases: [small bowl, snack dish]}
  - {name: chips, on: kitchen_counter, aliases: [crisps, bag of chips], states: {open: false}}
  - {name: scissors, on: kitchen_counter, aliases: [shears]}

human: {start: couch}
robot: {start: [7.0, 1.0]}

plan:
  - name: Tidy the coffee table
    aliases: [clear the coffee table, tidy up the living room]
    steps:
      - do: pickplace(magazines, shelf)
        human_s: 3.0
        robot: {success: 0.9, duration_s: 25.0}
      - do: pickplace(remote, console_table)
        human_s: 2.0
        robot: {success: 0.9, duration_s: 20.0}
      - do: pickplace(mug, sink)
        human_s: 3.0
        robot: {success: 0.85, duration_s: 25.0}
  - name: Wipe the dining table
    aliases: [clean the dining table, wipe the table]
    steps:
      - do: pickplace(sponge, dining_table)
        human_s: 2.0
        robot: {success: 0.9, duration_s: 20.0}
      - do: wipe(sponge, dining_table)
        human_s: 20.0
        robot: {success: 0.4, duration_s: 60.0}
      - do: pickplace(sponge, sink)
        human_s: 2.0
        robot: {success: 0.9, duration_s: 20.0}
  - name: Lay the tablecloth
    aliases: [put on the tablecloth, spread the tablecloth]
    steps:
      - do: cover(tablecloth, dining_table)
        human_s: 25.0
        robot: {success: 0.0, duration_s: 60.0}
  - name: Set the places
    aliases: [set the table, lay the places, set four places]
    steps:
      - do: pickplace(plates, dining_table)
        human_s: 8.0
        robot: {success: 0.85, duration_s: 30.0}
      - do: pickplace(cutlery, dining_table)
        human_s: 12.0
        robot: {success: 0.5, duration_s: 40.0}
      - do: fold(napkins)
        human_s: 30.0
        robot: {success: 0.0, duration_s: 60.0}
      - do: pickplace(napkins, dining_table)
        human_s: 6.0
        robot: {success: 0.9, duration_s: 25.0}
      - do: pickplace(wine_glasses, dining_table)
        human_s: 8.0
        robot: {success: 0.75, duration_s: 30.0, recoverable: false}
      - do: pickplace(water_glasses, dining_table)
        human_s: 8.0
        robot: {success: 0.8, duration_s: 30.0, recoverable: false}
  - name: Decorate the table
    aliases: [decorate, put out the flowers and candles, the centrepiece]
    steps:
      - do: pickplace(vase, dining_table)
        human_s: 3.0
        robot: {success: 0.85, duration_s: 25.0, recoverable: false}
      - do: pickplace(flowers, vase)
        human_s: 5.0
        robot: {success: 0.45, duration_s: 30.0}
      - do: pickplace(candles, dining_table)
        human_s: 3.0
        robot: {success: 0.9, duration_s: 25.0}
      - do: pickplace(lighter, dining_table)
        human_s: 2.0
        robot: {success: 0.9, duration_s: 20.0}
      - do: light(candles, lighter)
        human_s: 8.0
        robot: {success: 0.0, duration_s: 40.0}
  - name: Prepare the drinks
    aliases: [get the drinks, drinks, open the wine]
    steps:
      - do: pickplace(wine_bottle, dining_table)
        human_s: 3.0
        robot: {success: 0.85, duration_s: 25.0, recoverable: false}
      - do: pickplace(corkscrew, dining_table)
        human_s: 2.0
        robot: {success: 0.9, duration_s: 20.0}
      - do: pick_open_place(corkscrew, wine_bottle, dining_table)
        human_s: 20.0
        robot: {success: 0.0, duration_s: 60.0}
      - do: pickplace(water_jug, dining_table)
        human_s: 3.0
        robot: {success: 0.8, duration_s: 25.0}
      - do: pick_pour_place(water_jug, water_glasses, dining_table)
        human_s: 12.0
        robot: {success: 0.35, duration_s: 45.0, recoverable: false}
  - name: Heat the main course
    aliases: [heat the lasagna, warm up the lasagna, put the lasagna in the oven]
    steps:
      - do: turn_on(oven)
        human_s: 3.0
        robot: {success: 0.95, duration_s: 15.0}
      - do: pickplace(lasagna, oven)
        human_s: 4.0
        robot: {success: 0.7, duration_s: 30.0}
  - name: Make the salad
    aliases: [prepare the salad, the salad]
    steps:
      - do: pickplace(salad_bowl, kitchen_counter)
        human_s: 3.0
        robot: {success: 0.9, duration_s: 25.0}
      - do: pick_pour_place(lettuce, salad_bowl, kitchen_counter)
        human_s: 5.0
        robot: {success: 0.6, duration_s: 30.0}
      - do: pickplace(dressing, dining_table)
        human_s: 3.0
        robot: {success: 0.9, duration_s: 25.0}
  - name: Serve the food
    aliases: [serve dinner, bring the food to the table, serve]
    steps:
      - do: pickplace(bread_basket, kitchen_counter)
        human_s: 2.0
        robot: {success: 0.9, duration_s: 20.0}
      - do: cut_put(bread, bread_knife, bread_basket)
        human_s: 40.0
        robot: {success: 0.0, duration_s: 60.0}
      - do: pickplace(bread_basket, dining_table)
        human_s: 3.0
        robot: {success: 0.9, duration_s: 25.0}
      - do: pickplace(salad_bowl, dining_table)
        human_s: 3.0
        robot: {success: 0.85, duration_s: 25.0, recoverable: false}
      - do: pickplace(lasagna, dining_table)
        human_s: 5.0
        robot: {success: 0.25, duration_s: 35.0, recoverable: false}
  - name: Bring snacks to the couch
    aliases: [snacks, put out the chips, bring the crisps]
    steps:
      - do: pickplace(snack_bowl, coffee_table)
        human_s: 3.0
        robot: {success: 0.9, duration_s: 25.0}
      - do: pick_open_place(scissors, chips, kitchen_counter)
        human_s: 4.0
        robot: {success: 0.0, duration_s: 40.0}
      - do: pickplace(chips, coffee_table)
        human_s: 2.0
        robot: {success: 0.9, duration_s: 25.0}
      - do: pick_pour_place(chips, snack_bowl, coffee_table)
        human_s: 4.0
        robot: {success: 0.7, duration_s: 30.0}

# Which objects the simulated houses contain, where, and how big. This is the *world*, not the
# agent's prior: no agent code reads this file.
#
# weights: per room type, 0 = never, 1 = sometimes, 2 = often (ProcTHOR's scale).
#   For kitchen, living room, bedroom and bathroom they come from ProcTHOR's placement
#   annotations (shared/data/procthor-room-placement.json, allenai/procthor at 53d5bd4,
#   Apache-2.0) through the ProcTHOR types named in `procthor`: the weight is the largest over
#   those types. Where ProcTHOR has 0 or nothing for an object that real homes plainly have
#   (it samples wall decor, sinks and TVs by other mechanisms), and for the five room types it
#   does not cover (dining room, office room, gym, lounge, laundry room), the weight is our own
#   judgement, with the reason in `judgement`; `overrides` lists the ProcTHOR room types where
#   we deliberately depart from ProcTHOR (a test checks every other value against it).
# size_m: [width (along the wall it stands against), depth, height] ranges, metres, from common
#   furniture dimensions.
# place: wall (back against a wall), floor (free-standing), wall_mounted (hung on a wall at
#   mount_m height), on_top (on top of one of `on_top_of`); chairs also go around dining tables.
#   A category placed otherwise may still go on top of a host (`on_top_of`) with probability
#   `on_top_p`, at `on_top_scale` of its size (a pot plant on a table, clothes on a bed).
# required: room types that always get one (so every room type is recognisable).

room_types: [bedroom, living room, bathroom, kitchen, dining room, office room, gym, lounge,
             laundry room]

# Typical room sizes (metres, min and max of each side) and relative frequency in a house.
rooms:
  bedroom:      {side_m: [3.0, 4.5], count: [1, 3]}
  living room:  {side_m: [4.0, 6.0], count: [1, 1]}
  bathroom:     {side_m: [2.2, 3.0], count: [1, 2]}
  kitchen:      {side_m: [3.0, 4.5], count: [1, 1]}
  dining room:  {side_m: [3.2, 4.5], count: [0, 1]}
  office room:  {side_m: [2.8, 3.8], count: [0, 1]}
  gym:          {side_m: [3.0, 4.5], count: [0, 1]}
  lounge:       {side_m: [3.2, 4.5], count: [0, 1]}
  laundry room: {side_m: [2.2, 3.0], count: [0, 1]}

# Floor and wall colours per room type (RGB in [0, 1]); each room jitters them by its seed.
colours:
  bedroom:      {floor: [0.62, 0.48, 0.36], wall: [0.80, 0.78, 0.90]}
  living room:  {floor: [0.55, 0.40, 0.28], wall: [0.92, 0.88, 0.78]}
  bathroom:     {floor: [0.85, 0.87, 0.88], wall: [0.70, 0.85, 0.90]}
  kitchen:      {floor: [0.75, 0.72, 0.65], wall: [0.95, 0.93, 0.80]}
  dining room:  {floor: [0.50, 0.36, 0.26], wall: [0.88, 0.80, 0.72]}
  office room:  {floor: [0.45, 0.45, 0.48], wall: [0.85, 0.88, 0.85]}
  gym:          {floor: [0.25, 0.27, 0.30], wall: [0.80, 0.82, 0.84]}
  lounge:       {floor: [0.58, 0.44, 0.34], wall: [0.86, 0.84, 0.76]}
  laundry room: {floor: [0.80, 0.80, 0.78], wall: [0.90, 0.92, 0.95]}

objects:
  chair:
    procthor: [Chair]
    weights: {kitchen: 2, living room: 2, bedroom: 2, bathroom: 0, dining room: 2,
              office room: 2, gym: 0, lounge: 1, laundry room: 0}
    judgement: "dining and office rooms are where chairs are; gyms and laundry rooms rarely have them"
    size_m: [[0.42, 0.50], [0.45, 0.55], [0.85, 1.00]]
    place: floor
    required: [office room]
  table:
    procthor: [DiningTable, CoffeeTable, SideTable, Desk]
    weights: {kitchen: 1, living room: 2, bedroom: 2, bathroom: 1, dining room: 2,
              office room: 2, gym: 0, lounge: 2, laundry room: 1}
    judgement: "a dining table defines a dining room, a desk an office; lounges have coffee tables; laundry rooms a folding table"
    size_m: [[0.9, 1.8], [0.6, 1.0], [0.45, 0.76]]
    place: floor
    required: [dining room, office room]
  picture:
    procthor: [Painting]
    weights: {kitchen: 1, living room: 2, bedroom: 2, bathroom: 1, dining room: 2,
              office room: 1, gym: 1, lounge: 2, laundry room: 0}
    overrides: [kitchen, living room, bedroom, bathroom]
    judgement: "ProcTHOR hangs paintings by a separate wall-decor sampler (weight 0 in its table); pictures hang in most living spaces"
    size_m: [[0.4, 1.0], [0.03, 0.04], [0.3, 0.8]]
    place: wall_mounted
    mount_m: [1.2, 1.7]
  cabinet:
    procthor: [ShelvingUnit]
    weights: {kitchen: 2, living room: 2, bedroom: 1, bathroom: 1, dining room: 1,
              office room: 2, gym: 1, lounge: 1, laundry room: 2}
    overrides: [bathroom]
    judgement: "ProcTHOR has no Cabinet type (shelving units stand in); bathrooms have vanity cabinets; offices and laundry rooms have the most storage"
    size_m: [[0.6, 1.2], [0.4, 0.6], [0.8, 1.9]]
    place: wall
  cushion:
    procthor: [Pillow]
    weights: {kitchen: 0, living room: 2, bedroom: 2, bathroom: 0, dining room: 0,
              office room: 0, gym: 0, lounge: 2, laundry room: 0}
    judgement: "cushions go on sofas, seats and beds, so where those are"
    size_m: [[0.35, 0.5], [0.35, 0.5], [0.12, 0.2]]
    place: on_top
    on_top_of: [sofa, bed, seating]
  sofa:
    procthor: [Sofa]
    weights: {kitchen: 0, living room: 2, bedroom: 1, bathroom: 0, dining room: 0,
              office room: 1, gym: 0, lounge: 2, laundry room: 0}
    judgement: "lounges are sofa rooms; an office sometimes has a small couch"
    size_m: [[1.6, 2.4], [0.85, 1.0], [0.75, 0.9]]
    place: wall
    required: [living room]
  bed:
    procthor: [Bed]
    weights: {kitchen: 0, living room: 0, bedroom: 2, bathroom: 0, dining room: 0,
              office room: 0, gym: 0, lounge: 0, laundry room: 0}
    judgement: "beds are in bedrooms only"
    size_m: [[0.9, 1.8], [1.9, 2.1], [0.45, 0.6]]
    place: wall
    required: [bedroom]
  chest_of_drawers:
    procthor: [Dresser]
    weights: {kitchen: 0, living room: 2, bedroom: 2, bathroom: 1, dining room: 1,
              office room: 1, gym: 0, lounge: 1, laundry room: 1}
    judgement: "a sideboard in dining rooms, a filing chest in offices, a linen chest in laundry rooms"
    size_m: [[0.8, 1.4], [0.45, 0.55], [0.8, 1.1]]
    place: wall
  plant:
    procthor: [HousePlant]
    weights: {kitchen: 1, living room: 1, bedroom: 1, bathroom: 1, dining room: 1,
              office room: 1, gym: 1, lounge: 1, laundry room: 0}
    judgement: "house plants are found in any living space"
    size_m: [[0.3, 0.5], [0.3, 0.5], [0.6, 1.4]]
    place: floor
    on_top_of: [table, counter, chest_of_drawers]
    on_top_p: 0.4
    on_top_scale: 0.45
  sink:
    procthor: [Sink]
    weights: {kitchen: 2, living room: 0, bedroom: 0, bathroom: 2, dining room: 0,
              office room: 0, gym: 0, lounge: 0, laundry room: 1}
    overrides: [kitchen, bathroom]
    judgement: "ProcTHOR builds sinks into counters (weight 0 in its table); every bathroom and kitchen has one, laundry rooms often"
    size_m: [[0.5, 0.8], [0.45, 0.55], [0.82, 0.9]]
    place: wall
    required: [bathroom, kitchen]
  toilet:
    procthor: [Toilet]
    weights: {kitchen: 0, living room: 0, bedroom: 0, bathroom: 2, dining room: 0,
              office room: 0, gym: 0, lounge: 0, laundry room: 0}
    judgement: "toilets are in bathrooms only"
    size_m: [[0.38, 0.45], [0.65, 0.75], [0.75, 0.85]]
    place: wall
    required: [bathroom]
  stool:
    procthor: [Stool]
    weights: {kitchen: 2, living room: 1, bedroom: 1, bathroom: 0, dining room: 1,
              office room: 0, gym: 1, lounge: 1, laundry room: 1}
    judgement: "bar stools in kitchens; step stools in laundry rooms; a stool by gym equipment"
    size_m: [[0.35, 0.45], [0.35, 0.45], [0.45, 0.75]]
    place: floor
  towel:
    procthor: [Towel, HandTowel]
    weights: {kitchen: 1, living room: 0, bedroom: 0, bathroom: 2, dining room: 0,
              office room: 0, gym: 1, lounge: 0, laundry room: 2}
    overrides: [kitchen]
    judgement: "tea towels hang in kitchens (ProcTHOR: 0), gym towels in gyms, towels dry in laundry rooms"
    size_m: [[0.4, 0.7], [0.04, 0.06], [0.5, 0.9]]
    place: wall_mounted
    mount_m: [0.9, 1.4]
  tv_monitor:
    procthor: [Television, TVStand]
    weights: {kitchen: 0, living room: 2, bedroom: 1, bathroom: 0, dining room: 0,
              office room: 2, gym: 1, lounge: 2, laundry room: 0}
    overrides: [bedroom]
    judgement: "ProcTHOR places TVs on TV stands (Television weight 0, TVStand only in living rooms); bedrooms often have a TV, offices a monitor, gyms a screen"
    size_m: [[0.8, 1.4], [0.06, 0.1], [0.5, 0.85]]
    place: wall_mounted
    mount_m: [0.9, 1.4]
  shower:
    procthor: [ShowerHead, ShowerCurtain]
    weights: {kitchen: 0, living room: 0, bedroom: 0, bathroom: 2, dining room: 0,
              office room: 0, gym: 1, lounge: 0, laundry room: 0}
    judgement: "a home gym sometimes has its own shower"
    size_m: [[0.8, 1.0], [0.8, 1.0], [2.0, 2.1]]
    place: wall
  bathtub:
    procthor: []
    weights: {kitchen: 0, living room: 0, bedroom: 0, bathroom: 2, dining room: 0,
              office room: 0, gym: 0, lounge: 0, laundry room: 0}
    judgement: "ProcTHOR has no bathtub in its table; bathtubs are in bathrooms only"
    size_m: [[1.5, 1.8], [0.7, 0.8], [0.5, 0.6]]
    place: wall
  counter:
    procthor: [CounterTop]
    weights: {kitchen: 2, living room: 0, bedroom: 0, bathroom: 1, dining room: 1,
              office room: 0, gym: 0, lounge: 0, laundry room: 2}
    overrides: [bathroom]
    judgement: "vanity counters in bathrooms (ProcTHOR: 0), a buffet counter in dining rooms, a work counter in laundry rooms"
    size_m: [[1.2, 2.6], [0.6, 0.65], [0.88, 0.92]]
    place: wall
    required: [kitchen]
  fireplace:
    procthor: []
    weights: {kitchen: 0, living room: 1, bedroom: 0, bathroom: 0, dining room: 1,
              office room: 0, gym: 0, lounge: 1, laundry room: 0}
    judgement: "not in ProcTHOR's table; fireplaces are in living rooms, lounges and some dining rooms"
    size_m: [[1.2, 1.6], [0.35, 0.5], [1.0, 1.2]]
    place: wall
  gym_equipment:
    procthor: [Dumbbell]
    weights: {kitchen: 0, living room: 0, bedroom: 1, bathroom: 0, dining room: 0,
              office room: 0, gym: 2, lounge: 0, laundry room: 0}
    judgement: "a gym is defined by its equipment; an exercise bike sometimes stands in a bedroom"
    size_m: [[0.6, 1.8], [0.6, 0.9], [0.5, 1.4]]
    place: floor
    required: [gym]
  seating:
    procthor: [ArmChair, Ottoman]
    weights: {kitchen: 0, living room: 2, bedroom: 1, bathroom: 0, dining room: 0,
              office room: 1, gym: 1, lounge: 2, laundry room: 0}
    judgement: "armchairs in lounges; a bench in gyms; a reading chair in offices"
    size_m: [[0.75, 0.95], [0.75, 0.95], [0.8, 1.0]]
    place: floor
    required: [lounge]
  clothes:
    procthor: [Cloth, LaundryHamper]
    weights: {kitchen: 0, living room: 0, bedroom: 1, bathroom: 2, dining room: 0,
              office room: 0, gym: 1, lounge: 0, laundry room: 2}
    judgement: "laundry rooms are where clothes pile up; gym clothes in gyms"
    size_m: [[0.45, 0.7], [0.4, 0.55], [0.25, 0.6]]
    place: floor
    on_top_of: [bed, sofa, seating, table]
    on_top_p: 0.4
    on_top_scale: 0.5
  washing_machine:
    procthor: [WashingMachine, ClothesDryer]
    weights: {kitchen: 1, living room: 0, bedroom: 0, bathroom: 1, dining room: 0,
              office room: 0, gym: 0, lounge: 0, laundry room: 2}
    overrides: [kitchen]
    judgement: "an extra, open-vocabulary category: laundry rooms always, kitchens sometimes (ProcTHOR: 0)"
    size_m: [[0.6, 0.65], [0.6, 0.65], [0.85, 0.9]]
    place: wall
    required: [laundry room]

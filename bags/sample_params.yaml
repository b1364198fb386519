# Parameters of the run recorded in bags/sample (make sample-bag): the default graph with
# 320x240 images so the bag stays small.
/**:
  ros__parameters:
    use_sim_time: false

sim_bridge_node:
  ros__parameters:
    house_seed: 0
    image_width: 320
    image_height: 240
    rate_hz: 5.0

mapping_node:
  ros__parameters:
    # A 20 m map centred on the start (the default is 40 m from -20 m): the origin must move
    # with the size, or the robot sits in the map's corner and nothing past it is mapped.
    size_m: 20.0
    origin_x_m: -10.0
    origin_y_m: -10.0

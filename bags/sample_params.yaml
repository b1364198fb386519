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
    size_m: 20.0

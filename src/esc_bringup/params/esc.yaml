# Default parameters of the whole graph (ROS 2 parameter-file format).
# `esc launch` passes this file to every node; `esc launch --params FILE` replaces it.
# It sets only the values the graph depends on (the simulator's camera and mode, the detector,
# the map size, the prior backend, the method); every other parameter keeps its default.
# All of them, with defaults, ranges and descriptions, are in docs/parameters.md (generated
# from the code: `esc info --params`); test_config checks every name and value set here.
# The simulator is the graph's clock (/clock); every other node runs on simulated time. On a
# robot, set use_sim_time: false (or leave it out).
/**:
  ros__parameters:
    use_sim_time: true

sim_bridge_node:
  ros__parameters:
    use_sim_time: false
    house_seed: 0
    image_width: 640
    image_height: 480
    hfov_deg: 79.0
    depth_max_m: 5.0
    mode: realtime
    rate_hz: 10.0

perception_node:
  ros__parameters:
    threshold: 0.61
    backend: sim
    sim:  # the sim backend's own parameters, sim.* (docs/parameters.md)
      noise: paper

mapping_node:
  ros__parameters:
    resolution_m: 0.05
    size_m: 40.0

reasoning_node:
  ros__parameters:
    backend: embedding

planner_node:
  ros__parameters:
    method: esc
    solver: onehot

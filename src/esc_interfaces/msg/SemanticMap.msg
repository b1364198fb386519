# Semantic map: object instances and per-cell room labels over the same grid as /esc/map.
# header: stamp of the observation this map includes last; frame_id "map".
std_msgs/Header header
# Grid metadata, as in nav_msgs/OccupancyGrid (resolution m/cell, size, origin in map).
nav_msgs/MapMetaData info
esc_interfaces/ObjectInstance[] objects
# Room label names; room_ids refer to them 1-based (0 = no room label).
string[] room_labels
# Row-major (width * height) room index per cell, starting at cell (0, 0) like OccupancyGrid.data.
uint8[] room_ids
# Row-major confidence per cell of its room label, in percent (0..100).
uint8[] room_confidence
# Row-major, 1 where the depth camera saw structure higher than itself (walls, tall furniture):
# a line of sight over the map does not cross it (empty: not known).
uint8[] sight_blocked

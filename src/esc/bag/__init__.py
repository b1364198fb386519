"""MCAP bags in the rosbag2 layout (``<dir>/<dir>.mcap`` + ``metadata.yaml``), without ROS.

Written bags are what ``ros2 bag play``, Foxglove and the ``mcap`` library read: ros2msg
schemas, CDR messages, ``offered_qos_profiles`` on every channel.
"""

from esc.bag.errors import BagError
from esc.bag.io import BagInfo, BagReader, BagWriter, TopicInfo, bag_info

__all__ = ["BagError", "BagInfo", "BagReader", "BagWriter", "TopicInfo", "bag_info"]

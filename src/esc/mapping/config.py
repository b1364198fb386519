"""Configuration of the mapping node."""

from __future__ import annotations

from dataclasses import dataclass

from esc.config import param


@dataclass(frozen=True)
class MappingConfig:
    """Grid geometry in the ``map`` frame and the robot's size."""

    resolution_m: float = param(0.05, "Grid cell size.", unit="m", min=0.01, max=1.0)
    size_m: float = param(40.0, "Side of the square map.", unit="m", min=2.0, max=200.0)
    origin_x_m: float = param(-20.0, "x of the map's corner cell (0, 0) in map.", unit="m")
    origin_y_m: float = param(-20.0, "y of the map's corner cell (0, 0) in map.", unit="m")
    robot_radius_m: float = param(0.18, "Robot radius for inflation.", unit="m",
                                  min=0.0, max=1.0)
    camera_height_m: float = param(0.88, "Camera height above the floor.", unit="m",
                                   min=0.1, max=2.5)
    depth_max_m: float = param(5.0, "Depth range; farther readings are not mapped.",
                               unit="m", min=0.5, max=100.0)

    @property
    def cells(self) -> int:
        """Cells along each side."""
        return round(self.size_m / self.resolution_m)

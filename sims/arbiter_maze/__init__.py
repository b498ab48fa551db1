"""The 2D maze simulator: a disc robot with unicycle kinematics among walls, obstacles
and doors with cyan markers, on numpy only. It implements the core's Simulation
protocol (range scans, marker camera, odometer, collision flag) and knows nothing of
antigens, antibodies or arbiters.

Modules: :mod:`.geometry` (polygons, segments, the collision grid), :mod:`.raycast`
(range scans), :mod:`.world` (the world model and its YAML format), :mod:`.sim` (the
simulation), :mod:`.bitmap` (bitmaps to geometry), :mod:`.stage` (Player/Stage world
files), :mod:`.loaders` (the registered factories), :mod:`.reference` (a simple reactive
controller for checking world designs).
"""
from .loaders import M1, M2, load_stage_file, load_yaml_file, world_path
from .sim import MazeSim
from .world import DoorSpec, MazeWorld, load_yaml_world, make_door, world_from_dict

__all__ = ["M1", "M2", "MazeSim", "MazeWorld", "DoorSpec", "load_yaml_world", "world_from_dict",
           "make_door", "load_yaml_file", "load_stage_file", "world_path"]

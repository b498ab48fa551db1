"""Entry point of the maze simulator plugin: the paper's mazes M1 and M2 by name, and
world files in the YAML format (``.yaml``/``.yml``, see docs/worlds.md) and Player/Stage
world files (``.world``)."""
from arbiter_core import hookimpl

from .loaders import M1, M1_mirror, M1_small, M2, load_stage_file, load_yaml_file


@hookimpl
def arbiter_register(register):
    register.add_world("M1", M1, "the paper's maze M1 (rebuilt): 6 rooms, 5 doors, 21 m x 12 m")
    register.add_world("M1-mirror", M1_mirror, "M1 mirrored left to right (the generalisation maze)")
    register.add_world("M1-small", M1_small, "M1 scaled by 0.42 for a 0.105 m robot (a TurtleBot3 Burger): 8.8 m x 5 m")
    register.add_world("M2", M2, "the paper's maze M2 (rebuilt): 8 rooms, 7 doors, tighter, 22 m x 10 m")
    register.add_world_format(".yaml", load_yaml_file, "maze world in YAML (docs/worlds.md)")
    register.add_world_format(".yml", load_yaml_file, "maze world in YAML (docs/worlds.md)")
    register.add_world_format(".world", load_stage_file, "Player/Stage world file (map/floorplan bitmaps)")

"""arbiter_table: a fixed antigen -> antibody policy, the baseline of what the robot and maze allow."""
from .arbiter import HAND_POLICY, TableArbiter

__all__ = ["HAND_POLICY", "TableArbiter"]

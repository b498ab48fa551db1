"""The probabilistic arbiters R1-R9 of Table 4 and RL-only, presets of one configurable scheme."""
from .arbiter import ARBITERS, CONDITIONS, PRESET_CLASSES, PRESETS, ProbabilisticArbiter

__all__ = ["ARBITERS", "CONDITIONS", "PRESET_CLASSES", "PRESETS", "ProbabilisticArbiter"]

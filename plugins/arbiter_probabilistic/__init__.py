"""The probabilistic arbiters R1-R9 of Table 4 and RL-only, presets of one configurable scheme."""
from .arbiter import (ARBITERS, CONDITIONS, PRESET_CLASSES, PRESETS, ProbabilisticArbiter,
                      R1Arbiter, R2Arbiter, R3Arbiter, R4Arbiter, R5Arbiter, R6Arbiter,
                      R7Arbiter, R8Arbiter, R9Arbiter, RLOnlyArbiter)

__all__ = ["ARBITERS", "CONDITIONS", "PRESET_CLASSES", "PRESETS", "ProbabilisticArbiter",
           "RLOnlyArbiter", "R1Arbiter", "R2Arbiter", "R3Arbiter", "R4Arbiter", "R5Arbiter",
           "R6Arbiter", "R7Arbiter", "R8Arbiter", "R9Arbiter"]

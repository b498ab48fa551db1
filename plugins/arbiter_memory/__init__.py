"""The memory arbiter: the probabilistic arbiter of the paper's future work (Section 6)."""
from .arbiter import MemoryArbiter

__all__ = ["MemoryArbiter"]

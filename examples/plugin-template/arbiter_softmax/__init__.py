"""arbiter-softmax: an example third-party arbiter plugin for arbiter."""
from .arbiter import SoftmaxArbiter

__all__ = ["SoftmaxArbiter"]
__version__ = "0.1.0"

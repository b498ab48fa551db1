"""The idiotypic arbiter I_D of Whitbrook, Aickelin and Garibaldi (Eqs. 6-13)."""
from .arbiter import IdiotypicArbiter

__all__ = ["IdiotypicArbiter"]

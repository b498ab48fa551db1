"""Entry point of the memory plugin: registers the ``memory`` arbiter and its
choice rule (which ``arbiter analyze`` fits to other systems' alternatives)."""
from arbiter_core import hookimpl

from .arbiter import MemoryArbiter, choice_logits


@hookimpl
def arbiter_register(register):
    register.add_arbiter(MemoryArbiter)
    register.add_choice_rule("memory", choice_logits, "the memory arbiter's choice of alternatives (features 2, 4)")

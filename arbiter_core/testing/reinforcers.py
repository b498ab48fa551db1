"""ScriptedReinforcer: a reinforcer with scripted taus, for tests and examples."""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from ..errors import ArbiterInputError
from ..interfaces import IterationOutcome, Readings, Reinforcer
from ..network import Presentation


class ScriptedReinforcer(Reinforcer):
    """A reinforcer whose taus are scripted: a list (cycled) or a callable.

    ``taus`` is a sequence of numbers, used in order and cycled when exhausted
    (``cycle=False``: running out is an error), or a callable
    ``taus(index, presentation, outcome) -> float`` where ``index`` counts the
    calls to :meth:`score` since :meth:`reset`. :meth:`next_tau` gives the next
    tau without readings, for loops that have none (see ``examples/embed_minimal.py``).
    """

    name = "scripted"

    def __init__(self, taus: Sequence[float] | Callable[..., float] = (0.0,), *, cycle: bool = True):
        if callable(taus):
            self._fn: Callable[..., float] | None = taus
            self._taus: tuple[float, ...] = ()
        else:
            try:
                values = tuple(float(t) for t in taus)
            except (TypeError, ValueError):
                raise ArbiterInputError(f"taus: expected numbers or a callable, got {taus!r}") from None
            if not values:
                raise ArbiterInputError("taus: expected at least one tau")
            if not all(math.isfinite(t) for t in values):
                raise ArbiterInputError(f"taus: expected finite numbers, got {values}")
            self._fn, self._taus = None, values
        self.cycle = bool(cycle)
        self.index = 0

    def reset(self) -> None:
        """Start the script again."""
        self.index = 0

    def next_tau(self, presentation: Presentation | None = None,
                 outcome: IterationOutcome | None = None) -> float:
        """The next scripted tau (advances the script)."""
        i = self.index
        if self._fn is not None:
            tau = float(self._fn(i, presentation, outcome))
        elif i < len(self._taus) or self.cycle:
            tau = self._taus[i % len(self._taus)]
        else:
            raise ArbiterInputError(f"taus: the script of {len(self._taus)} taus is exhausted")
        self.index = i + 1
        return tau

    def score(self, before: Readings, after: Readings, presentation: Presentation,
              outcome: IterationOutcome) -> float:
        return self.next_tau(presentation, outcome)

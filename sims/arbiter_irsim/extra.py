"""The optional IR-SIM dependency: imported on first use, or a one-line error naming the extra."""
from __future__ import annotations

import contextlib
import io
from typing import Any

from arbiter_core.errors import ArbiterInputError

#: The one line printed when IR-SIM is missing.
MISSING = "IR-SIM is not installed; install the extra with: pip install -e '.[irsim]'"


def require_irsim() -> Any:
    """The ``irsim`` module, or an :class:`ArbiterInputError` naming the extra."""
    try:
        with contextlib.redirect_stdout(io.StringIO()):   # it prints each matplotlib backend it tries
            import irsim
    except ImportError:
        raise ArbiterInputError(MISSING) from None
    return irsim

"""Titles that fit their figure: text wrapped to the width it is drawn in."""
from __future__ import annotations

import textwrap

#: Average character width as a share of the font size (DejaVu Sans, mixed text).
CHAR_WIDTH = 0.58


def wrap_to(text: str, width_in: float, fontsize: float) -> str:
    """``text`` broken into lines (at spaces) that fit ``width_in`` inches at ``fontsize`` points."""
    chars = max(8, int(width_in * 72.0 / (CHAR_WIDTH * fontsize)))
    return "\n".join(textwrap.wrap(text, chars, break_long_words=False, break_on_hyphens=False)) or text

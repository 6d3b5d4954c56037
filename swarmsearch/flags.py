"""Command-line values: the argparse types of counts and amounts, one rule for every command."""

from __future__ import annotations

import argparse
import math
from typing import Callable

__all__ = ["number_type"]


def number_type(kind: type, *, positive: bool) -> Callable[[str], int | float]:
    """An argparse ``type``: a finite ``kind`` (``int`` or ``float``) above 0 (``positive``) or at least 0.

    Raises (from the returned parser):
        argparse.ArgumentTypeError: one line naming the text (``not an integer: 'x'``,
            ``must be positive: '0'``, ``must be non-negative: '-1'``).
    """
    noun = "an integer" if kind is int else "a number"

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not {noun}: {text!r}") from None
        if not math.isfinite(value) or (value <= 0 if positive else value < 0):
            raise argparse.ArgumentTypeError(f"must be {'positive' if positive else 'non-negative'}: {text!r}")
        return value

    parse.__name__ = f"{'positive' if positive else 'non-negative'} {kind.__name__}"
    return parse

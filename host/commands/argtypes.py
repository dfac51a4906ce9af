"""Typed argparse ``type=`` parsers shared by the ``omnipen`` sub-commands.

Each parser turns one command-line word into a value or raises
:class:`argparse.ArgumentTypeError` with a one-line message, which argparse prints after the
option name (``argument --epsilon: must be a positive number: '0'``) before exiting with 2.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import overload

from protocol.outfiles import output_file

__all__ = ["number", "odd_or_zero", "output_file"]


@overload
def number(
    kind: type[int],
    *,
    above: int | None = None,
    at_least: int | None = None,
    at_most: int | None = None,
) -> Callable[[str], int]: ...
@overload
def number(
    kind: type[float] = float,
    *,
    above: float | None = None,
    at_least: float | None = None,
    at_most: float | None = None,
) -> Callable[[str], float]: ...
def number(
    kind: type[int] | type[float] = float,
    *,
    above: float | None = None,
    at_least: float | None = None,
    at_most: float | None = None,
) -> Callable[[str], float]:
    """A parser of ``kind`` (int or float) within the bounds given; floats must be finite.

    ``above`` is an exclusive lower bound, ``at_least`` an inclusive one, ``at_most`` an
    inclusive upper bound.  ``number(above=0)`` is a positive finite float,
    ``number(int, at_least=0)`` a non-negative integer.
    """
    if kind not in (int, float):
        raise TypeError(f"kind must be int or float, not {kind!r}")
    if above is not None and at_least is not None:
        raise ValueError("give at most one lower bound: above or at_least")
    what = _describe(kind, above, at_least, at_most)
    noun = "an integer" if kind is int else "a number"

    def parse(text: str) -> float:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not {noun}: {text!r}") from None
        if (
            (kind is float and not math.isfinite(value))
            or (above is not None and not value > above)
            or (at_least is not None and not value >= at_least)
            or (at_most is not None and not value <= at_most)
        ):
            raise argparse.ArgumentTypeError(f"must be {what}: {text!r}")
        return value

    parse.__name__ = kind.__name__  # argparse names the type in some of its own messages
    return parse


def _describe(
    kind: type[int] | type[float],
    above: float | None,
    at_least: float | None,
    at_most: float | None,
) -> str:
    """The constraint in words, as in "must be <...>"."""
    if above == 0 and at_most is None:
        return "a positive integer" if kind is int else "a positive number"
    bounds = []
    if above is not None:
        bounds.append(f"> {above:g}")
    if at_least is not None:
        bounds.append(f">= {at_least:g}")
    if at_most is not None:
        bounds.append(f"<= {at_most:g}")
    if not bounds:
        return "an integer" if kind is int else "a finite number"
    return " and ".join(bounds) if kind is int else "a number " + " and ".join(bounds)


def odd_or_zero(text: str) -> int:
    """An image kernel size: 0 (off) or a positive odd integer."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 0 or (value and value % 2 == 0):
        raise argparse.ArgumentTypeError(f"must be 0 or an odd kernel size: {text!r}")
    return value

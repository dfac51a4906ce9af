"""One module per ``omnipen`` sub-command; see :mod:`host.cli`."""

from __future__ import annotations

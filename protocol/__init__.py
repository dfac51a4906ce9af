"""omnipen's versioned binary packet protocol: the single source of truth for host and device."""

from __future__ import annotations

"""The omnipen host: picture-to-trajectory planner, robot client and command-line interface."""

from __future__ import annotations

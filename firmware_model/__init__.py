"""Cycle-accurate fixed-point model of the omnipen robot's FPGA controller, and its plant."""

from __future__ import annotations

from pathlib import Path

from firmware_model._jitcache import invalidate_if_changed

invalidate_if_changed(Path(__file__).parent)

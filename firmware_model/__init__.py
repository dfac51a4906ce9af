"""Cycle-accurate fixed-point model of the omnipen robot's FPGA controller, and its plant."""

from __future__ import annotations

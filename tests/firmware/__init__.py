"""Tests of the cycle-accurate firmware model, its plant and the float reference."""

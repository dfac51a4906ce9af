"""Tests of the Amaranth RTL against firmware_model and the protocol package."""

"""Tests of the robot client (host/client) and its commands."""

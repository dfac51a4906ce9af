"""RTL of the robot's FPGA controller (Amaranth HDL), checked bit for bit against firmware_model."""

"""End-to-end tests: omnipen draw through a real pty (or a real robot with --port)."""

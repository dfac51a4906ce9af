"""``python -m host`` runs the omnipen command line."""

from __future__ import annotations

from host.cli import exit_now, main

exit_now(main())

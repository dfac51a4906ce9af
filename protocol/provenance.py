"""Which omnipen wrote a file: the package version and the protocol version it speaks.

Record files carry :func:`provenance`, so a replay that differs from its recording can say
whether another omnipen made it.  (Drawing reports do not: the package metadata lookup costs
about 0.2 s, which every ``omnipen draw`` would pay.)
"""

from __future__ import annotations

from protocol.messages import PROTO_MAJOR, PROTO_MINOR

#: The protocol version as ``MAJOR.MINOR``.
PROTOCOL_VERSION = f"{PROTO_MAJOR}.{PROTO_MINOR}"


def omnipen_version() -> str:
    """The installed omnipen package's version, ``unknown`` in a source tree never installed.

    Looked up only when asked for: the metadata scan costs tens of milliseconds."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("omnipen")
    except PackageNotFoundError:
        return "unknown"


def provenance() -> dict[str, str]:
    """``{"omnipen": package version, "protocol": "MAJOR.MINOR"}``."""
    return {"omnipen": omnipen_version(), "protocol": PROTOCOL_VERSION}


def describe(prov: dict[str, str] | None) -> str:
    """``omnipen 0.1.0, protocol 1.2``; ``an unknown omnipen`` for a file that names none."""
    if not prov:
        return "an unknown omnipen"
    return f"omnipen {prov.get('omnipen', 'unknown')}, protocol {prov.get('protocol', 'unknown')}"

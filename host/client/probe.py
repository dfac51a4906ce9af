"""Find omnipen devices: list candidate serial ports and ask each one HELLO.

:func:`candidate_ports` lists what pyserial's ``list_ports`` finds (USB adapters,
``/dev/rfcomm*`` Bluetooth links, on-board UARTs, symlinks to them) plus any ports named
explicitly (an emulator's ``/dev/pts/N`` or its ``--link``).  :func:`probe` opens one port,
sends HELLO and waits a short time for HELLO_REPLY; it never raises for an unanswered or
unopenable port, it says why.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from host.client.session import DeviceInfo, Session
from protocol.errors import NoAnswerError, OmnipenError

#: How long ``omnipen ports`` waits for each port to answer HELLO.
PROBE_TIMEOUT_S = 0.6


@dataclass(frozen=True)
class PortInfo:
    """One candidate port: its path, what the OS says it is, and what answered on it."""

    device: str
    description: str
    device_info: DeviceInfo | None = None
    problem: str | None = None  # why nothing answered (None if not probed or answered)

    @property
    def answered(self) -> bool:
        return self.device_info is not None


def candidate_ports(extra: Sequence[str] = ()) -> list[PortInfo]:
    """pyserial's list of serial ports (symlinks included), then ``extra``, without repeats."""
    from serial.tools import list_ports

    seen: set[str] = set()
    out: list[PortInfo] = []
    for p in sorted(list_ports.comports(include_links=True), key=lambda p: p.device):
        if p.device not in seen:
            seen.add(p.device)
            desc = p.description if p.description and p.description != "n/a" else ""
            out.append(PortInfo(p.device, desc or (p.hwid if p.hwid != "n/a" else "")))
    for name in extra:
        if name not in seen:
            seen.add(name)
            out.append(PortInfo(name, ""))
    return out


def probe(url: str, timeout_s: float = PROBE_TIMEOUT_S) -> DeviceInfo | str:
    """The device answering HELLO on ``url``, or a one-line reason why none did."""
    session = Session(url, hello_timeout_s=timeout_s)
    try:
        return session.open()
    except NoAnswerError:
        return f"no answer to HELLO within {timeout_s:g} s"
    except OmnipenError as err:
        text = str(err)
        prefix = f"cannot open port {url}: "
        return text[len(prefix) :] if text.startswith(prefix) else text
    except Exception as err:  # a port that misbehaves must not stop the listing
        return f"{type(err).__name__}: {err}"
    finally:
        session.close()


def scan(extra: Sequence[str] = (), timeout_s: float = PROBE_TIMEOUT_S) -> list[PortInfo]:
    """Every candidate port, probed."""
    out = []
    for cand in candidate_ports(extra):
        found = probe(cand.device, timeout_s)
        if isinstance(found, DeviceInfo):
            out.append(PortInfo(cand.device, cand.description, device_info=found))
        else:
            out.append(PortInfo(cand.device, cand.description, problem=found))
    return out

"""Opening ports: pyserial URLs and paths work; missing or bogus ports give a PortError."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from host.client.port import open_port
from protocol.errors import PortError


@pytest.mark.parametrize(
    ("url", "reason"),
    [
        ("/dev/omnipen-no-such-port", "no such device"),
        ("socket://127.0.0.1:1", "refused"),
        ("bogus://x", "not known"),
    ],
)
def test_unopenable_port_is_one_line_port_error(url: str, reason: str) -> None:
    with pytest.raises(PortError) as exc:
        open_port(url)
    text = str(exc.value)
    assert url in text and reason in text
    assert "\n" not in text


def test_pty_and_symlink_and_spy_open_the_same_device(tmp_path: Path) -> None:
    master, slave = os.openpty()
    link = tmp_path / "rfcomm0"
    link.symlink_to(os.ttyname(slave))
    try:
        for url in (os.ttyname(slave), str(link), f"spy://{link}?file={tmp_path / 'spy.txt'}"):
            port = open_port(url)
            try:
                port.write(b"\x00\x03\x11\x13ping")
                port.flush()
                assert os.read(master, 100) == b"\x00\x03\x11\x13ping"
            finally:
                port.close()
    finally:
        os.close(slave)
        os.close(master)
    assert "ping" in (tmp_path / "spy.txt").read_text()

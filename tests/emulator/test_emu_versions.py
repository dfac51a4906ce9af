"""Protocol 1.1 and 1.2 against older peers, both ways (docs/PROTOCOL.md §3).

* A 1.0 host still configures and draws on the current (1.2) device: its CONFIGURE comes
  from a frozen copy of the 1.0 encoder below (construct layout and framing typed out
  here), and the device keeps its geometry and sends it no addition of 1.1 (SIM_REPORT
  without ink ends) or 1.2 (every STATUS on BULK, none on the CONTROL lane).
* A 1.1 host never sends the 1.1 geometry to a 1.0 device: the client's job set-up builds
  the 1.0 CONFIGURE (byte for byte the frozen encoder's payload) for a device of minor 0.
"""

from __future__ import annotations

import zlib

import numpy as np
import pytest
from cobs import cobs
from construct import Int16ul, Int32ul, Struct

from firmware_model.emulator.bridge import CoreBridge
from firmware_model.emulator.cosim import cosimulate
from firmware_model.emulator.device import DeviceConfig, EmulatedDevice
from firmware_model.emulator.scripted_host import ScriptedHost
from host.client.job import DrawJob, JobOptions
from host.client.robot import RobotSettings
from host.client.session import DeviceInfo
from protocol import framing, schema
from protocol import messages as m
from tests.emulator.helpers import square

#: The CONFIGURE payload of protocol 1.0, frozen (30 bytes).
FROZEN_1_0_CONFIGURE = Struct(
    "d_max_um" / Int32ul,
    "wheel_step_max" / Int32ul,
    "k1_q16" / Int32ul,
    "k2_q16" / Int32ul,
    "kp_q16" / Int32ul,
    "ki_q16" / Int32ul,
    "kd_q16" / Int32ul,
    "watchdog_ms" / Int16ul,
)


def frozen_payload(c: m.Configure) -> bytes:
    return FROZEN_1_0_CONFIGURE.build(
        {
            "d_max_um": c.limits.d_max_um,
            "wheel_step_max": c.limits.wheel_step_max,
            "k1_q16": c.gains.k1_q16,
            "k2_q16": c.gains.k2_q16,
            "kp_q16": c.gains.kp_q16,
            "ki_q16": c.gains.ki_q16,
            "kd_q16": c.gains.kd_q16,
            "watchdog_ms": c.watchdog_ms,
        }
    )


def frozen_frame(c: m.Configure, seq: int) -> bytes:
    """A 1.0 host's CONFIGURE frame: header 0x10, type 0x02, seq, flags SEQ; CRC; COBS."""
    body = bytes([0x10, 0x02, seq, 0x01]) + frozen_payload(c)
    return cobs.encode(body + zlib.crc32(body).to_bytes(4, "little")) + b"\x00"


CONFIG_1_0 = m.Configure(
    m.Limits(d_max_um=2000, wheel_step_max=2238),
    m.Gains(20 << 16, 20 << 16, 1 << 16, 66, 6 << 16),
    watchdog_ms=777,
)
GEOMETRY = m.Geometry(r1_nm=56_200_000, r2_nm=56_300_000, l_nm=12_300_000, d_nm=49_500_000)


def _draw(host: ScriptedHost) -> tuple[ScriptedHost, CoreBridge]:
    dev = EmulatedDevice(DeviceConfig(boot_epoch=4))
    res = cosimulate(dev, host, speed=None)
    assert res.finished
    core = dev.core
    assert isinstance(core, CoreBridge)
    return host, core


def test_a_1_0_host_configures_and_draws_on_the_current_device() -> None:
    # The 1.0 host's link speaks 1.0; its CONFIGURE bytes are the frozen encoder's.
    assert framing.encode(CONFIG_1_0, 0, version=(1, 0)) == frozen_frame(CONFIG_1_0, 0)
    host = ScriptedHost(square(10.0), configure=CONFIG_1_0, version=(1, 0))
    heard = bytearray()
    receive = host.receive

    def listen(data: bytes, now: float) -> None:
        heard.extend(data)
        receive(data, now)

    host.receive = listen  # type: ignore[method-assign]
    host, core = _draw(host)
    frames = [
        f for f in framing.FrameDecoder((1, 15)).feed(bytes(heard)) if isinstance(f, framing.Frame)
    ]
    status_lanes = {f.lane for f in frames if isinstance(f.message, m.Status)}
    assert status_lanes == {m.Lane.BULK}  # the periodic ones too: a 1.0 host drops CONTROL
    assert core.core.profile.watchdog_ms == 777  # configured
    assert core.core.profile.wheel_radii_mm == (56.25, 56.25)  # geometry kept
    assert not host.log.naks
    rep = host.report
    assert rep is not None and rep.ink_ends is None  # no 1.1 addition to a 1.0 host


def test_a_1_1_host_sets_the_geometry_and_gets_the_ink_ends() -> None:
    c = m.Configure(CONFIG_1_0.limits, CONFIG_1_0.gains, 777, GEOMETRY)
    host, core = _draw(ScriptedHost(square(10.0), configure=c))
    p = core.core.profile
    assert (p.r1_mm, p.r2_mm, p.l_mm, p.d_mm) == (56.2, 56.3, 12.3, 49.5)
    rep = host.report
    assert rep is not None and rep.ink_ends is not None
    ink = np.concatenate(core.ink_strokes())
    first = (rep.ink_ends.first_x_um / 1000, rep.ink_ends.first_y_um / 1000)
    assert np.allclose(first, ink[0], atol=0.0005)


class _Stop(Exception):
    pass


class _FakeSession:
    """Records what the job sends during its set-up, then stops it."""

    def __init__(self, minor: int) -> None:
        self.device = DeviceInfo(
            "fake", 1, minor, 1, m.Capability(0), 256, 0.02, 56.25, 12.25, 50.0, 450_000
        )
        self.sent: list[m.Message] = []
        self.on_event = None

    def send(self, message: m.Message) -> int:
        self.sent.append(message)
        return 0

    def wait_until(self, *args: object) -> None:
        raise _Stop


@pytest.mark.parametrize("minor", [0, 1])
def test_the_client_sends_the_geometry_only_to_a_1_1_device(minor: int) -> None:
    session = _FakeSession(minor)
    robot = RobotSettings(r1_mm=56.2, r2_mm=56.3)
    xy, pen = np.zeros((2, 2)), np.ones(2, bool)
    job = DrawJob(session, xy, pen, 0.02, JobOptions(robot=robot), say=lambda _: None)  # type: ignore[arg-type]
    with pytest.raises(_Stop):
        job._prepare()
    [configure] = [x for x in session.sent if isinstance(x, m.Configure)]
    payload = schema.PAYLOADS[m.MsgType.CONFIGURE].build(configure)
    if minor == 0:
        assert configure.geometry is None and payload == frozen_payload(configure)
    else:  # completed from HELLO_REPLY's L and D
        assert configure.geometry == m.Geometry(56_200_000, 56_300_000, 12_250_000, 50_000_000)
        assert payload[:30] == frozen_payload(configure) and len(payload) == 46

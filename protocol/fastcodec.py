"""``struct`` fast paths for the payload layouts of :mod:`protocol.schema`, derived from them.

The construct layouts stay the single source of truth for the wire format, but parsing or
building a message through construct costs about 100 µs, several times a frame's line time
on a fast host.  At import this module walks each layout of :data:`protocol.schema.PAYLOADS`
and, where it consists only of fixed-size fields (integers, ``IntEnum``/``IntFlag``
adapters, bit-0 booleans, fixed ``Bytes``, nested fixed records) optionally followed by one
count-prefixed array of fixed records (a batch's points), compiles it into one
:class:`struct.Struct`.  A layout it does not recognise (HELLO_REPLY's Pascal string, the
``Optional`` fields protocol 1.1 appends to CONFIGURE and SIM_REPORT, anything a later
minor adds) simply gets no fast path; those are once-a-session messages.

:func:`encode_payload` and :func:`decode_payload` return ``None`` whenever they cannot
reproduce construct's result exactly (an out-of-range value, a wrong type, a short payload,
an unknown enum code, a count over its bound): :mod:`protocol.framing` then takes the
construct path, so errors and their messages are construct's own.
tests/protocol/test_proto_fastcodec.py checks fast path == construct on random messages and
random payload bytes.
"""

from __future__ import annotations

import dataclasses
import struct
from collections.abc import Callable
from typing import Any

from construct import (
    Array,
    Bytes,
    Construct,
    FocusedSeq,
    FormatField,
    Rebuild,
    Renamed,
    Struct,
)

from protocol import messages as m
from protocol.schema import (
    PAYLOADS,
    Bit0Adapter,
    BoundedCount,
    DataclassAdapter,
    IntEnumAdapter,
    IntFlagAdapter,
    TupleAdapter,
)


class _Unsupported(Exception):
    """A layout this module does not compile (it keeps the construct path)."""


class _Record:
    """A fixed-size record of one dataclass, compiled to a struct format plus two small
    generated functions (Python source in :attr:`source`, for reading):

    * ``decode(v, i, extra)``: the dataclass from the struct values ``v[i:]`` (``extra``
      is the trailing array's tuple, if the record has one);
    * ``flat(o, out)``: append ``o``'s struct values to ``out``, raising ``TypeError`` or
      ``ValueError`` where construct would refuse to build ``o``.
    """

    def __init__(self, adapter: DataclassAdapter) -> None:
        struct_ = adapter.subcon
        if type(struct_) is not Struct:
            raise _Unsupported(type(struct_).__name__)
        self.cls = adapter.cls
        self.fmt = ""
        self.count = 0  # struct values (a nested record counts its own)
        self.array: tuple[str, int, _Record] | None = None  # trailing (name, limit, record)
        self._env: dict[str, Any] = {"cls": self.cls}
        self._dec: list[str] = []  # keyword arguments of the dataclass call
        self._enc: list[str] = []  # statements appending to ``out``
        subcons = list(struct_.subcons)
        for k, sub in enumerate(subcons):
            if type(sub) is not Renamed or not sub.name:
                raise _Unsupported("unnamed field")
            inner = _unname(sub)  # "name" / field * "docs" nests two Renamed
            if k == len(subcons) - 1 and type(inner) is TupleAdapter:
                self.array = (sub.name, *_prefixed_array(inner.subcon))
                self._dec.append(f"{sub.name}=extra")
                continue
            self._field(sub.name, inner)
        names = {f.name for f in dataclasses.fields(self.cls)}
        if names != {a.split("=")[0] for a in self._dec}:
            raise _Unsupported(f"{self.cls.__name__}: fields differ from the dataclass")
        self.struct = struct.Struct("<" + self.fmt)
        self.size = self.struct.size
        self.source = (
            f"def decode(v, i=0, extra=None):\n    return cls({', '.join(self._dec)})\n"
            "def flat(o, out):\n"
            "    if type(o) is not cls:\n        raise TypeError(type(o).__name__)\n"
            + "".join(f"    {line}\n" for line in self._enc)
        )
        exec(compile(self.source, f"<fastcodec {self.cls.__name__}>", "exec"), self._env)
        self.decode: Callable[..., Any] = self._env["decode"]
        self.flat: Callable[[Any, list[Any]], None] = self._env["flat"]

    def _field(self, name: str, inner: Construct) -> None:
        v = f"v[i + {self.count}]"
        if type(inner) is FormatField:
            self._fmt(inner)
            self._dec.append(f"{name}={v}")
            self._enc.append(f"out.append(o.{name})")
        elif type(inner) is IntEnumAdapter and type(inner.subcon.subcon) is FormatField:
            self._fmt(inner.subcon.subcon)  # IntEnumAdapter(Enum(FormatField))
            self._env[f"E_{name}"] = inner.cls
            self._dec.append(f"{name}=E_{name}({v})")
            self._enc.append(f"out.append(int(E_{name}(o.{name})))")
        elif type(inner) is IntFlagAdapter and type(inner.subcon) is FormatField:
            self._fmt(inner.subcon)
            self._env[f"F_{name}"] = inner.cls
            self._dec.append(f"{name}=F_{name}({v})")
            self._enc.append(f"out.append(int(o.{name}))")
        elif type(inner) is Bit0Adapter and type(inner.subcon) is FormatField:
            self._fmt(inner.subcon)
            self._dec.append(f"{name}=({v} & 1) == 1")
            self._enc += [  # Bit0Adapter builds only a bool
                f"if type(o.{name}) is not bool:",
                f"    raise TypeError('{name}')",
                f"out.append(int(o.{name}))",
            ]
        elif type(inner) is Bytes and type(inner.length) is int:
            self.fmt += f"{inner.length}s"
            self.count += 1
            self._dec.append(f"{name}={v}")
            self._enc += [  # struct would pad or truncate; construct insists on the length
                f"if type(o.{name}) is not bytes or len(o.{name}) != {inner.length}:",
                f"    raise TypeError('{name}')",
                f"out.append(o.{name})",
            ]
        elif type(inner) is DataclassAdapter:
            rec = _Record(inner)
            if rec.array is not None:
                raise _Unsupported("array inside a nested record")
            self._env[f"R_{name}"] = rec
            self._dec.append(f"{name}=R_{name}.decode(v, i + {self.count})")
            self._enc.append(f"R_{name}.flat(o.{name}, out)")
            self.fmt += rec.fmt
            self.count += rec.count
        else:
            raise _Unsupported(type(inner).__name__)

    def _fmt(self, field: FormatField) -> None:
        fmt = field.fmtstr
        if fmt[0] != "<" or len(fmt) != 2:
            raise _Unsupported(f"format {fmt!r}")
        self.fmt += fmt[1]
        self.count += 1


def _unname(c: Construct) -> Construct:
    while type(c) is Renamed:
        c = c.subcon
    return c


def _prefixed_array(seq: Construct) -> tuple[int, _Record]:
    """(count limit, element record) of ``PrefixedArray(BoundedCount(Int8ul, n), record)``."""
    if type(seq) is not FocusedSeq or len(seq.subcons) != 2:
        raise _Unsupported("not a PrefixedArray")
    count, items = (_unname(s) for s in seq.subcons)
    if type(count) is not Rebuild or type(items) is not Array:
        raise _Unsupported("not a PrefixedArray")
    bound = count.subcon
    if type(bound) is not BoundedCount or type(bound.subcon) is not FormatField:
        raise _Unsupported("unbounded array count")
    if bound.subcon.fmtstr != "<B" or type(items.subcon) is not DataclassAdapter:
        raise _Unsupported("array layout")
    rec = _Record(items.subcon)
    if rec.array is not None:
        raise _Unsupported("nested array")
    return bound.limit, rec


def _compile() -> dict[type, _Record]:
    out: dict[type, _Record] = {}
    for layout in PAYLOADS.values():
        if type(layout) is not DataclassAdapter:
            continue
        try:
            rec = _Record(layout)
        except _Unsupported:
            continue
        out[rec.cls] = rec
    return out


#: Compiled layouts by message class (the classes without one use construct).
RECORDS: dict[type, _Record] = _compile()
_BY_CODE: dict[int, _Record] = {
    int(code): RECORDS[layout.cls] for code, layout in PAYLOADS.items() if layout.cls in RECORDS
}


def encode_payload(message: m.Message) -> bytes | None:
    """The payload bytes construct would build for ``message``, or None (use construct)."""
    rec = RECORDS.get(type(message))
    if rec is None:
        return None
    try:
        vals: list[Any] = []
        rec.flat(message, vals)
        head = rec.struct.pack(*vals)
        if rec.array is None:
            return head
        name, limit, item = rec.array
        items = getattr(message, name)
        if len(items) > limit:
            return None
        flat: list[Any] = []
        for it in items:
            item.flat(it, flat)
        return head + bytes((len(items),)) + struct.pack("<" + item.fmt * len(items), *flat)
    except (TypeError, ValueError, OverflowError, struct.error, AttributeError):
        return None


def decode_payload(code: int, payload: bytes) -> tuple[m.Message, int] | None:
    """``(message, trailing bytes)`` as construct would parse type ``code``, or None."""
    rec = _BY_CODE.get(code)
    if rec is None:
        return None
    try:
        size = rec.size
        if len(payload) < size:
            return None
        vals = rec.struct.unpack_from(payload)
        if rec.array is None:
            return rec.decode(vals), len(payload) - size
        _, limit, item = rec.array
        if len(payload) < size + 1:
            return None
        n = payload[size]
        end = size + 1 + n * item.size
        if n > limit or len(payload) < end:
            return None
        dec = item.decode
        items = tuple([dec(v) for v in item.struct.iter_unpack(payload[size + 1 : end])])
        return rec.decode(vals, 0, items), len(payload) - end
    except (ValueError, TypeError):
        return None

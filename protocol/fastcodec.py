"""``struct`` fast paths for the payload layouts of :mod:`protocol.schema`, derived from them.

The construct layouts stay the single source of truth for the wire format, but parsing or
building a message through construct costs about 100 µs, several times a frame's line time
on a fast host.  At import this module walks each layout of :data:`protocol.schema.PAYLOADS`
and, where it consists only of fixed-size fields (integers, ``IntEnum``/``IntFlag``
adapters, bit-0 booleans, fixed ``Bytes``, nested fixed records) optionally followed by one
count-prefixed array of fixed records (a batch's points), compiles it into one
:class:`struct.Struct` (one per array length) and two generated functions, ``pack`` and
``unpack``, that move every field between the struct values and the dataclass in one call,
the array's elements in one loop.  A frozen dataclass's ``__init__`` sets each field through
``object.__setattr__``, which is most of what decoding 16 points costs; ``unpack`` fills a
new instance's ``__dict__`` in field order instead, which gives an equal object with the same
``vars()`` (the tests compare both with construct's).  A layout it does not recognise
(HELLO_REPLY's Pascal string, the ``Optional`` fields protocol 1.1 appends to CONFIGURE and
SIM_REPORT, anything a later minor adds) simply gets no fast path; those are
once-a-session messages.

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


def _fills_dict(cls: type) -> bool:
    """Whether an instance of ``cls`` may be made by filling ``__dict__`` (what its dataclass
    ``__init__`` does, minus the frozen ``__setattr__`` detour): no ``__post_init__`` to run,
    no ``__slots__``."""
    return cls.__dictoffset__ != 0 and not hasattr(cls, "__post_init__")


class _Record:
    """A fixed-size record of one dataclass, compiled to a struct format plus code lines that
    :func:`_compile_codec` assembles into ``pack``/``unpack`` (Python source in
    :attr:`source`, for reading)."""

    def __init__(self, adapter: DataclassAdapter, env: dict[str, Any], tag: str) -> None:
        struct_ = adapter.subcon
        if type(struct_) is not Struct:
            raise _Unsupported(type(struct_).__name__)
        self.cls = adapter.cls
        self.tag = tag  # unique name prefix of this record's globals in ``env``
        self.env = env
        env[f"C{tag}"] = self.cls
        self.fmt = ""
        self.count = 0  # struct values (a nested record counts its own)
        self.array: tuple[str, int, _Record] | None = None  # trailing (name, limit, record)
        self._dec: dict[str, str] = {}  # field -> expression of struct value {v}[{k}] (offset k)
        self._nested: list[tuple[str, _Record, int]] = []  # (field, record, first value)
        self._enc: list[tuple[str, str]] = []  # (kind, field) in struct order
        subcons = list(struct_.subcons)
        for k, sub in enumerate(subcons):
            if type(sub) is not Renamed or not sub.name:
                raise _Unsupported("unnamed field")
            inner = _unname(sub)  # "name" / field * "docs" nests two Renamed
            if k == len(subcons) - 1 and type(inner) is TupleAdapter:
                self.array = (sub.name, *_prefixed_array(inner.subcon, env, tag + "i"))
                self._dec[sub.name] = "items"
                continue
            self._field(sub.name, inner)
        names = [f.name for f in dataclasses.fields(self.cls)]
        if set(names) != set(self._dec):
            raise _Unsupported(f"{self.cls.__name__}: fields differ from the dataclass")
        self.names = names
        self.struct = struct.Struct("<" + self.fmt)
        self.size = self.struct.size

    def _field(self, name: str, inner: Construct) -> None:
        k = self.count
        t = self.tag
        if type(inner) is FormatField:
            self._fmt(inner)
            self._dec[name] = f"{{v}}[{k}]"
            self._enc.append(("int", name))
        elif type(inner) is IntEnumAdapter and type(inner.subcon.subcon) is FormatField:
            self._fmt(inner.subcon.subcon)  # IntEnumAdapter(Enum(FormatField))
            # Code -> member, and anything equal to a member's value -> its code: the
            # lookups IntEnum(x) makes first (an unhashable x misses and takes construct).
            members = dict(inner.cls._value2member_map_)
            self.env[f"E{t}_{name}"] = members
            self.env[f"M{t}_{name}"] = {code: int(member) for code, member in members.items()}
            self._dec[name] = f"E{t}_{name}[{{v}}[{k}]]"
            self._enc.append(("enum", name))
        elif type(inner) is IntFlagAdapter and type(inner.subcon) is FormatField:
            self._fmt(inner.subcon)
            self.env[f"F{t}_{name}"] = inner.cls
            self._dec[name] = f"F{t}_{name}({{v}}[{k}])"
            self._enc.append(("flag", name))
        elif type(inner) is Bit0Adapter and type(inner.subcon) is FormatField:
            self._fmt(inner.subcon)
            self._dec[name] = f"({{v}}[{k}] & 1) == 1"
            self._enc.append(("bool", name))
        elif type(inner) is Bytes and type(inner.length) is int:
            self.fmt += f"{inner.length}s"
            self.count += 1
            self._dec[name] = f"{{v}}[{k}]"
            self._enc.append((f"bytes{inner.length}", name))
        elif type(inner) is DataclassAdapter:
            rec = _Record(inner, self.env, f"{t}_{name}")
            if rec.array is not None:
                raise _Unsupported("array inside a nested record")
            self._nested.append((name, rec, k))
            self._dec[name] = f"o{t}_{name}"
            self._enc.append(("record", name))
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

    def build_lines(self, v: str, base: int = 0) -> list[str]:
        """Lines making ``o{tag}`` from the struct values ``v[base:]``."""
        lines: list[str] = []
        for _, rec, k in self._nested:
            lines += rec.build_lines(v, base + k)
        t = self.tag
        exprs = {
            name: expr if name in {n for n, _, _ in self._nested} else _shift(expr, v, base)
            for name, expr in self._dec.items()
        }
        if _fills_dict(self.cls):
            lines.append(f"o{t} = new(C{t})")
            if self.names:
                lines.append(f"d = o{t}.__dict__")
            lines += [f"d[{name!r}] = {exprs[name]}" for name in self.names]
        else:
            args = ", ".join(f"{name}={exprs[name]}" for name in self.names)
            lines.append(f"o{t} = C{t}({args})")
        return lines

    def value_lines(self, src: str) -> tuple[list[str], list[str]]:
        """(checking lines, value expressions in struct order) of the object ``src``; the
        lines raise where construct would refuse to build it."""
        t = self.tag
        lines = [f"if type({src}) is not C{t}:", "    raise TypeError"]
        values: list[str] = []
        for kind, name in self._enc:
            attr = f"{src}.{name}"
            if kind == "int":
                values.append(attr)
            elif kind == "enum":
                values.append(f"M{t}_{name}[{attr}]")
            elif kind == "flag":
                values.append(f"int({attr})")  # IntFlagAdapter builds int(x)
            elif kind == "bool":  # Bit0Adapter builds only a bool
                lines += [f"if type({attr}) is not bool:", "    raise TypeError"]
                values.append(attr)
            elif kind.startswith("bytes"):  # struct would pad or truncate a wrong length
                lines += [
                    f"if type({attr}) is not bytes or len({attr}) != {kind[5:]}:",
                    "    raise TypeError",
                ]
                values.append(attr)
            else:
                rec = next(r for n, r, _ in self._nested if n == name)
                more, vals = rec.value_lines(attr)
                lines += more
                values += vals
        return lines, values


def _shift(expr: str, v: str, base: int) -> str:
    """``expr`` (a template on ``{v}[k]``) reading ``v[base + k]``."""
    if "{v}[" not in expr:
        return expr  # "items": the array, built apart
    head, rest = expr.split("{v}[", 1)
    k, tail = rest.split("]", 1)
    return f"{head}{v}[{base + int(k)}]{tail}"


def _unname(c: Construct) -> Construct:
    while type(c) is Renamed:
        c = c.subcon
    return c


def _prefixed_array(seq: Construct, env: dict[str, Any], tag: str) -> tuple[int, _Record]:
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
    rec = _Record(items.subcon, env, tag)
    if rec.array is not None:
        raise _Unsupported("nested array")
    return bound.limit, rec


class Codec:
    """The compiled fast path of one payload layout.

    ``pack(message)`` returns the payload bytes or raises (TypeError, KeyError,
    struct.error, ...) where construct might refuse; ``unpack(payload)`` returns
    ``(message, trailing bytes)`` or raises (KeyError for an unknown enum code, IndexError
    or struct.error for a short payload, ValueError for a count over its bound).
    """

    def __init__(self, layout: DataclassAdapter) -> None:
        env: dict[str, Any] = {"new": object.__new__}
        rec = _Record(layout, env, "")
        self.cls = rec.cls
        self.record = rec
        env["S"] = rec.struct
        lines, values = rec.value_lines("o")
        pack = ["def pack(o):", *(f"    {x}" for x in lines)]
        unpack = ["def unpack(p):", "    v = S.unpack_from(p)"]
        if rec.array is None:
            pack.append(f"    return S.pack({', '.join(values)})")
            unpack += [f"    {x}" for x in rec.build_lines("v")]
            unpack.append(f"    return o, len(p) - {rec.size}")
        else:
            name, limit, item = rec.array
            env["SN"] = [
                struct.Struct("<" + rec.fmt + "B" + item.fmt * n) for n in range(limit + 1)
            ]
            env["SI"] = item.struct
            item_lines, item_values = item.value_lines("it")
            pack += [
                f"    items = o.{name}",
                "    n = len(items)",
                "    flat = []",
                "    for it in items:",
                *(f"        {x}" for x in item_lines),
                f"        flat += ({', '.join(item_values)},)",
                f"    return SN[n].pack({', '.join(values)}, n, *flat)",
            ]
            end = f"{rec.size + 1} + n * {item.size}"
            unpack += [
                f"    n = p[{rec.size}]",
                f"    if n > {limit} or len(p) < {end}:",
                "        raise ValueError(n)",
                "    out = []",
                f"    for w in SI.iter_unpack(p[{rec.size + 1} : {end}]):",
                *(f"        {x}" for x in item.build_lines("w")),
                f"        out.append(o{item.tag})",
                "    items = tuple(out)",
                *(f"    {x}" for x in rec.build_lines("v")),
                f"    return o, len(p) - ({end})",
            ]
        #: The generated Python source, for reading.
        self.source = "\n".join(pack + unpack) + "\n"
        exec(compile(self.source, f"<fastcodec {self.cls.__name__}>", "exec"), env)
        self.pack: Callable[[Any], bytes] = env["pack"]
        self.unpack: Callable[[bytes], tuple[Any, int]] = env["unpack"]


def _compile() -> dict[type, Codec]:
    out: dict[type, Codec] = {}
    for layout in PAYLOADS.values():
        if type(layout) is not DataclassAdapter:
            continue
        try:
            codec = Codec(layout)
        except _Unsupported:
            continue
        out[codec.cls] = codec
    return out


#: Compiled layouts by message class (the classes without one use construct).
RECORDS: dict[type, Codec] = _compile()
_PACK = {cls: codec.pack for cls, codec in RECORDS.items()}
_UNPACK = {
    int(code): RECORDS[layout.cls].unpack
    for code, layout in PAYLOADS.items()
    if layout.cls in RECORDS
}
_ARRAYS = {cls: c.record.array[0] for cls, c in RECORDS.items() if c.record.array is not None}
# The last message encoded and its payload: the link core encodes each sequenced message
# once when it is queued (to refuse a bad one early) and again when it goes out.  Every
# message is frozen, so the same object gives the same bytes; a batch counts only if its
# array (the points) is a tuple (a list could have changed).
_last: tuple[object, bytes] = (None, b"")


def encode_payload(message: m.Message) -> bytes | None:
    """The payload bytes construct would build for ``message``, or None (use construct)."""
    global _last
    last = _last
    if message is last[0]:
        return last[1]
    pack = _PACK.get(type(message))
    if pack is None:
        return None
    try:
        payload = pack(message)
    except (
        TypeError,
        ValueError,
        KeyError,
        IndexError,
        OverflowError,
        struct.error,
        AttributeError,
    ):
        return None
    array = _ARRAYS.get(type(message))
    if array is None or type(getattr(message, array)) is tuple:
        _last = (message, payload)
    return payload


def decode_payload(code: int, payload: bytes) -> tuple[m.Message, int] | None:
    """``(message, trailing bytes)`` as construct would parse type ``code``, or None."""
    unpack = _UNPACK.get(code)
    if unpack is None:
        return None
    try:
        return unpack(payload)
    except (ValueError, TypeError, KeyError, IndexError, AttributeError, struct.error):
        return None

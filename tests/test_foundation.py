"""The package foundation: the CLI shell, the error tree and the TOML config loader."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from host.cli import main
from protocol import errors
from protocol.tomlconfig import from_mapping, load_toml


def test_help_exits_zero(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    assert "omnipen" in capsys.readouterr().out


def test_unknown_command_is_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["no-such-command"])
    assert exc.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


def test_every_error_derives_from_base() -> None:
    classes = [
        obj
        for obj in vars(errors).values()
        if isinstance(obj, type)
        and issubclass(obj, Exception)
        and obj.__module__ == errors.__name__
    ]
    assert len(classes) > 5
    for cls in classes:
        assert issubclass(cls, errors.OmnipenError)
        assert cls.__name__ in (errors.__doc__ or ""), f"{cls.__name__} missing from the tree"


@dataclasses.dataclass(frozen=True)
class _Cfg:
    speed: float = 1.0
    name: str = "x"


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"bogus": 1}, "unknown key(s) bogus"),
        ({"speed": "fast"}, "speed must be float"),
        ({"name": 3}, "name must be str"),
    ],
)
def test_from_mapping_rejects(data: dict[str, object], message: str) -> None:
    with pytest.raises(errors.ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        from_mapping(_Cfg, data)


def test_from_mapping_accepts_int_for_float(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    path.write_text('speed = 2\nname = "y"\n')
    assert from_mapping(_Cfg, load_toml(path)) == _Cfg(2.0, "y")


def test_load_toml_errors(tmp_path: Path) -> None:
    with pytest.raises(errors.ConfigError, match="no such file"):
        load_toml(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("= nope")
    with pytest.raises(errors.ConfigError, match="invalid TOML"):
        load_toml(bad)

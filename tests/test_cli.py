"""The command line: its error contract (one line on stderr, exit 2) and output."""

from __future__ import annotations

import json

from animat_cl import Config
from animat_cl.cli import main


def test_config_prints_loadable_defaults(capsys):
    assert main(["config"]) == 0
    out = capsys.readouterr().out
    assert Config.from_toml_text(out) == Config()


def test_config_file_roundtrip_and_docs(tmp_path, capsys):
    path = tmp_path / "c.toml"
    Config.from_dict({"swim": {"dt": 0.04}}).to_toml(path)
    assert main(["config", str(path)]) == 0
    assert Config.from_toml_text(capsys.readouterr().out).swim.dt == 0.04
    assert main(["config", "--docs"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert any(line.startswith("swim.dt = 0.08  # ") for line in lines)


def test_bad_config_exits_2_with_one_line(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text("[swim]\nno_such_key = 1\n")
    assert main(["config", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "swim.no_such_key" in err[0] and str(path) in err[0]


def test_missing_config_file_exits_2(tmp_path, capsys):
    assert main(["config", str(tmp_path / "nope.toml")]) == 2
    assert "nope.toml" in capsys.readouterr().err


def test_devices_json_lists_pocl(capsys):
    assert main(["devices", "--json"]) == 0
    labels = json.loads(capsys.readouterr().out)
    assert any("Portable Computing Language" in label for label in labels)

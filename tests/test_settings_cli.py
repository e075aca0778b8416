"""`--set KEY=VALUE` on every engine command, `terra settings`, `terra graph --json`, replays."""

from __future__ import annotations

import json

import pytest

from game.cli import main

ENGINE_COMMANDS = ["play", "demo", "render", "record", "profile", "graph"]


@pytest.mark.parametrize("cmd", ENGINE_COMMANDS)
def test_every_engine_command_takes_set(cmd, capsys):
    with pytest.raises(SystemExit):
        main([cmd, "--help"])
    assert "--set KEY=VALUE" in capsys.readouterr().out


def test_settings_lists_every_key_with_type_default_range_help(capsys):
    assert main(["settings", "--json", "--mod", "game/mods/heat_haze.py"]) == 0
    rows = {r["key"]: r for r in json.loads(capsys.readouterr().out)}
    assert {"shadow.enabled", "shadow.resolution", "sea.enabled", "tonemap.exposure",
            "vegetation.enabled", "heat_haze.strength"} <= set(rows)
    res = rows["shadow.resolution"]
    assert res["type"] == "int" and res["default"] == 1024 and res["range"] == [128, 4096]
    assert all(r["help"] for r in rows.values())
    assert main(["settings"]) == 0 and "tonemap.exposure" in capsys.readouterr().out


@pytest.mark.parametrize("item, message", [
    ("shadow.resolution=nan", "shadow.resolution: expected an integer"),
    ("shadow.resolution=99999", "out of range"),
    ("shadow.enabled=perhaps", "expected true or false"),
    ("nosuch.key=1", "unknown setting 'nosuch.key' (known: "),
    ("shadow", "expected KEY=VALUE"),
    ("sky.day_length=nan", "sky.day_length: "),
    ("sky.day_length=-5", "out of range"),
    ("sky.cloud_coverage=2", "out of range"),
    ("sky.clouds=maybe", "expected true or false"),
    ("shadow.cascades=9", "out of range"),
    ("shadow.cull=back", "shadow.cull: "),
])
def test_bad_settings_are_one_error_line(item, message, capsys):
    assert main(["graph", "--scene", "mesh", "--set", item]) == 2
    err = capsys.readouterr().err
    assert err.startswith("terra graph: error: ") and message in err and err.count("\n") == 1


def test_graph_json_follows_the_settings(capsys):
    assert main(["graph", "--scene", "mesh", "--size", "320x180", "--json"]) == 0
    on = json.loads(capsys.readouterr().out)
    assert main(["graph", "--scene", "mesh", "--size", "320x180", "--json",
                 "--set", "shadow.enabled=false", "--set", "vegetation.enabled=0"]) == 0
    off = json.loads(capsys.readouterr().out)
    names = {p["name"] for p in on["passes"]} - {p["name"] for p in off["passes"]}
    assert names == {"shadow", "shadow.terrain", "shadow.vegetation", "gbuffer.vegetation"}
    lighting = next(p for p in on["passes"] if p["name"] == "lighting")
    assert lighting["stage"] == "LIGHTING" and "shadow_map#3" in lighting["reads"]
    hdr = next(r for r in on["resources"] if r["name"] == "hdr")
    assert hdr["size"] == [320, 180] and hdr["format"] == "rgba16f"
    assert on["texture_units"]["max_per_pass"] <= on["texture_units"]["available"]


def test_settings_are_recorded_in_replays(tmp_path, capsys):
    out = tmp_path / "s.replay"
    assert main(["record", "--ticks", "3", "--scene", "mesh", "--out", str(out),
                 "--set", "shadow.distance=120"]) == 0
    config = next(json.loads(line.split(" ", 1)[1]) for line in out.read_text().splitlines()
                  if line.startswith("config "))
    assert config["settings"] == {"graphics.preset": "high", "shadow.distance": "120"}
    from engine.replay import Recording
    from game.commands.replay import _app_factory

    app = _app_factory([])(Recording.load(out))
    with app:
        app.start()
        assert app.settings.value("shadow.distance") == 120.0


def test_graph_sets_no_system_up(monkeypatch, capsys):
    """`terra graph` compiles the graph without setting systems up: it used to start the app,
    which ran the river's SPH warm-up (seconds of simulation) to print a graph."""
    from engine.schedule import System
    from game.scene import DEFAULT_CONFIG

    def refuse(self, app):
        raise AssertionError(f"terra graph set up system {self.name!r}")

    monkeypatch.setattr(System, "setup", refuse)
    monkeypatch.setitem(DEFAULT_CONFIG, "river_water", True)
    for cls in _subclasses(System):
        if "setup" in vars(cls):
            monkeypatch.setattr(cls, "setup", refuse)
    assert main(["graph", "--size", "320x180", "--json"]) == 0
    passes = {p["name"] for p in json.loads(capsys.readouterr().out)["passes"]}
    assert "water.composite" in passes  # the river's fluid passes are in the graph


def _subclasses(cls):
    for sub in cls.__subclasses__():
        yield sub
        yield from _subclasses(sub)

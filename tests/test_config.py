"""Config: typed reads of the app's configuration, errors naming the key."""

from __future__ import annotations

import pytest

from engine.app import App
from engine.config import Config, ConfigError


def test_typed_reads_convert_and_default():
    cfg = Config({"spacing": 2, "size": "513", "half": 4.0, "sync": "yes", "world": "a.store",
                  "ring": None})
    assert cfg.number("spacing") == 2.0 and isinstance(cfg.number("spacing"), float)
    assert cfg.integer("size") == 513 and cfg.integer("half") == 4
    assert cfg.flag("sync") is True and cfg.flag("missing", False) is False
    assert cfg.text("world") == "a.store"
    assert cfg.optional_text("ring") is None and cfg.optional_text("nothing") is None
    assert cfg.integer("ring", 7) == 7  # None counts as missing


@pytest.mark.parametrize("entries, read, message", [
    ({"spacing": "wide"}, lambda c: c.number("spacing"), "config 'spacing': expected a number"),
    ({"spacing": True}, lambda c: c.number("spacing"), "config 'spacing': expected a number"),
    ({"spacing": float("inf")}, lambda c: c.number("spacing"), "expected a number"),
    ({"size": 2.5}, lambda c: c.integer("size"), "config 'size': expected an integer"),
    ({"size": [1]}, lambda c: c.integer("size"), "config 'size': expected an integer"),
    ({"sync": "maybe"}, lambda c: c.flag("sync"), "config 'sync': expected true or false"),
    ({"world": 3}, lambda c: c.text("world"), "config 'world': expected a string"),
    ({}, lambda c: c.integer("size"), "config 'size' is missing"),
])
def test_wrong_values_name_the_key(entries, read, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        read(Config(entries))


def test_the_app_keeps_its_config_as_a_config():
    app = App(config={"spacing": "3"})
    try:
        assert isinstance(app.config, Config) and app.config.number("spacing") == 3.0
    finally:
        app.close()

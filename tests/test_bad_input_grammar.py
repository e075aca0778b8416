"""Hostile spellings of numbers, names and settings: each is one `terra CMD: error:` line
naming what is wrong, exit status 2, before any work starts."""

from __future__ import annotations

import numpy as np
import pytest

from engine.config import Config, ConfigError
from engine.errors import TerraError
from engine.numbers import parse_float, parse_int
from engine.replay import FORMAT_VERSION, Recording, ReplayError
from engine.settings import SettingsError
from game.cli import main
from game.scene import build_app
from systems.menu import MenuModel

ODD_INTS = ["1_024", "２０４８", "١٠٢٤", " 12", "12\n", "+", "", "0x10", "1e3", "٣"]
ODD_FLOATS = ["1_0.5", "０.5", "٠.٥", "1.5\n", "1..5", "1e", "e5", ".", "1.0_0", "0.5 "]


def refused(argv: list[str], capsys: pytest.CaptureFixture[str], *needles: str) -> str:
    """Run `terra argv`; assert exit 2 and one error line holding every needle; return it."""
    rc = main(argv)
    out = capsys.readouterr()
    lines = out.err.splitlines()
    assert rc == 2, out
    assert len(lines) == 1 and lines[0].startswith("terra") and ": error: " in lines[0], out.err
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


# -- 1. one number grammar ----------------------------------------------------------------

@pytest.mark.parametrize("text", ODD_INTS)
def test_parse_int_takes_ascii_digits_only(text):
    with pytest.raises(ValueError):
        parse_int(text)


@pytest.mark.parametrize("text", ODD_FLOATS + ["inf", "nan"])
def test_parse_float_takes_ascii_digits_only(text):
    with pytest.raises(ValueError):
        parse_float(text)


def test_parse_float_non_finite_only_when_asked():
    assert parse_float("-inf", nonfinite=True) == float("-inf")
    assert parse_float("3.", nonfinite=False) == 3.0 and parse_float("-.5e-2") == -0.005
    assert parse_int("-0042") == -42 and parse_int("+7") == 7


CLI_NUMBERS = [
    (["worldgen", "--size", "1_025"], "--size"),
    (["worldgen", "--size", "２０４９"], "--size"),
    (["worldgen", "--size", "١٠٢٥"], "--size"),
    (["worldgen", "--seed", "1_0"], "--seed"),
    (["render", "--seed", "٣"], "--seed"),
    (["render", "--frames", "1_0"], "--frames"),
    (["render", "--size", "６４０x360"], "--size"),
    (["render", "--size", "64_0x360"], "--size"),
    (["render", "--time-of-day", "０.5"], "--time-of-day"),
    (["profile", "--compare", ".", ".", "--alpha", "0.0_1"], "--alpha"),
    (["cameras", "--seed", "1_0"], "--seed"),
    (["cameras", "--seed", "-1"], "--seed"),
]


@pytest.mark.parametrize("argv, needle", CLI_NUMBERS, ids=[" ".join(a) for a, _ in CLI_NUMBERS])
def test_cli_numbers_are_ascii_only(argv, needle, capsys):
    refused(argv, capsys, needle)


@pytest.mark.parametrize("value", ["1_0", "１", "٢", "2.0"])
def test_set_int_setting_is_ascii_only(value, capsys):
    refused(["graph", "--set", f"shadow.cascades={value}"], capsys, "shadow.cascades",
            "expected an integer")


@pytest.mark.parametrize("value", ["0.5_0", "０.5", "٠٫٥", "inf"])
def test_set_float_setting_is_ascii_only(value, capsys):
    refused(["graph", "--set", f"sky.cloud_coverage={value}"], capsys, "sky.cloud_coverage")


@pytest.mark.parametrize("value", ["1_024", "２", "٣"])
def test_config_strings_use_the_same_grammar(value):
    with pytest.raises(ConfigError, match="world_size"):
        Config(world_size=value).integer("world_size")
    with pytest.raises(ConfigError, match="spacing"):
        Config(spacing=value).number("spacing")
    assert Config(world_size=" 65 ").integer("world_size") == 65


@pytest.mark.parametrize("bad, good", [
    ("seed 1_0", "seed 10"), ("seed ３", "seed 3"), ("seed ١", "seed 1"),
    ("ticks 1_0", "ticks 10"), ("hash-every ２", "hash-every 2"),
    ("e ٠ key W press", "e 0 key W press"), ("e 0 move 1_0 0", "e 0 move 10 0"),
    ("e 0 move ０.5 0", "e 0 move 0.5 0"),
])
def test_replay_numbers_are_ascii_only(bad, good):
    lines = {"seed": "seed 0", "ticks": "ticks 3"}

    def text(line: str) -> str:
        body = {**lines, line.split()[0]: line}
        return "\n".join([f"terra-replay {FORMAT_VERSION}", *body.values(), "end 0 x"]) + "\n"

    Recording.loads(text(good), "odd.replay")
    with pytest.raises(ReplayError, match=r"odd.replay:\d+: malformed line"):
        Recording.loads(text(bad), "odd.replay")


def test_recipe_toml_refuses_odd_digits_with_the_line(tmp_path, capsys):
    path = tmp_path / "odd.toml"
    path.write_text("seed = 1\nsize = ６５\n")
    refused(["worldgen", "--config", str(path)], capsys, "odd.toml", "line 2")


# -- 3. --view names resources of the graph -----------------------------------------------

@pytest.mark.parametrize("view, needle", [
    ("nope", "'nope' is not a texture"), ("hdr#2", "'hdr#2' is not a texture"),
    ("t_hdr", "'t_hdr' is not a texture"), ("ldr,sph.particles", "'sph.particles'"),
    (",", "no resource names"), ("", "no resource names"),
])
def test_view_names_a_resource(view, needle, tmp_path, capsys):
    line = refused(["render", "--scene", "mesh", "--size", "64x36", "--view", view,
                    "--out", str(tmp_path / "x.png")], capsys, "--view", needle, "valid: ")
    assert "albedo" in line and "ldr" in line
    assert not (tmp_path / "x.png").exists()


def test_view_of_a_switched_off_feature_is_accepted():
    """`ao` exists only while ssao is on; the tile shows the default until it is switched on."""
    app = build_app(0, {"scene": "mesh", "mesh_size": 17, "buffer_view": ["ldr", "ao", "bloom_up1"]},
                    gl=None, script=None, use_entry_points=False)
    app.close()
    with pytest.raises(TerraError, match="'sky.environment' is not a texture"):
        build_app(0, {"scene": "mesh", "mesh_size": 17, "buffer_view": ["sky.environment"]},
                  gl=None, script=None, use_entry_points=False)


# -- 4. contradictory settings ------------------------------------------------------------

@pytest.mark.parametrize("first, second", [("exposure.min_ev=20", "exposure.max_ev=-20"),
                                           ("exposure.max_ev=-20", "exposure.min_ev=20"),
                                           ("exposure.min_ev=13", "exposure.enabled=true")])
def test_exposure_range_upside_down_is_refused(first, second, capsys):
    refused(["graph", "--set", first, "--set", second], capsys, "exposure.min_ev",
            "exposure.max_ev", "at most")


def test_related_settings_apply_together_in_any_order():
    """14..18 is fine although min_ev 14 alone would be above the default max_ev 12."""
    for order in (["exposure.min_ev", "exposure.max_ev"], ["exposure.max_ev", "exposure.min_ev"]):
        values = {"exposure.min_ev": "14", "exposure.max_ev": "18"}
        app = build_app(0, {"scene": "mesh", "mesh_size": 17,
                            "settings": {k: values[k] for k in order}},
                        gl=None, script=None, use_entry_points=False)
        assert (app.settings.value("exposure.min_ev"), app.settings.value("exposure.max_ev")) \
            == (14.0, 18.0)
        app.close()


def test_menu_change_that_inverts_the_range_is_reverted_with_a_warning():
    app = build_app(0, {"scene": "mesh", "mesh_size": 17, "settings": {"menu.enabled": "true"}},
                    gl=None, script=None, use_entry_points=False)
    with app:
        app.start()
        heard: list[str] = []
        app.settings.listeners.append(lambda key, value: heard.append(key))
        model = app.resources[MenuModel]
        assert not model.try_set("exposure.min_ev", 15.0)  # the slider, past max_ev 12
        assert app.settings.value("exposure.min_ev") == -12.0 and not heard
        assert model.warning and "exposure.max_ev 12" in model.warning
        with pytest.raises(SettingsError, match="min_ev must be at most max_ev"):
            app.settings.set("exposure.max_ev", -13.0)
        assert app.settings.value("exposure.max_ev") == 12.0
        assert model.try_set("exposure.min_ev", 11.0) and model.warning is None


@pytest.mark.gl
def test_fresnel_view_shows_the_water_over_the_scene(gl_ctx):
    """water.debug=fresnel drew black wherever no SPH fluid was (a whole frame without it);
    now every water surface shows its Fresnel reflectance in grey over the scene."""
    frames = {}
    for debug in ("none", "fresnel"):
        app = build_app(0, {"scene": "mesh", "mesh_size": 33, "settings": {"water.debug": debug}},
                        gl=gl_ctx, size=(64, 36), script=None, use_entry_points=False)
        with app:
            app.start()
            app.frame(1 / 60)
            frames[debug] = app.runtime.read_output()[..., :3].astype(float)
    shaded, fresnel = frames["none"], frames["fresnel"]
    changed = np.abs(shaded - fresnel).sum(-1) > 6
    grey = fresnel.max(-1) - fresnel.min(-1) < 3
    assert fresnel.mean() > 20
    assert changed.mean() > 0.1 and (changed & grey).sum() == changed.sum()  # the sea, in grey
    assert (~changed).mean() > 0.1  # the sky and the land as they were


# -- 6. no command -------------------------------------------------------------------------

def test_no_command_is_one_error_line_with_a_hint(capsys):
    assert main([]) == 2
    out = capsys.readouterr()
    assert out.out == ""  # not the whole help
    (line,) = out.err.splitlines()
    assert line.startswith("terra: error: no command given") and "`terra --help`" in line
    assert "render" in line and "worldgen" in line


# -- 2. empty names and flags that did nothing ---------------------------------------------

def test_empty_camera_name_lists_the_cameras(tmp_path, capsys):
    refused(["render", "--camera", "", "--size", "64x36", "--out", str(tmp_path / "x.png")],
            capsys, "unknown camera ''", "spring", "overview")
    refused(["render", "--camera", "", "--scene", "mesh", "--size", "64x36",
             "--out", str(tmp_path / "x.png")], capsys, "--camera ''", "no named cameras")
    assert not (tmp_path / "x.png").exists()


def test_preview_with_out_is_refused_before_any_work(tmp_path, capsys):
    refused(["worldgen", "--size", "65", "--out", str(tmp_path / "w.terra"),
             "--preview", str(tmp_path / "p.png")], capsys, "--preview", "--out")
    assert list(tmp_path.iterdir()) == []


def test_dump_recipe_with_out_is_written(tmp_path, capsys):
    from engine.terrain.recipe import WorldRecipe
    from engine.world.store import WorldStore

    store, dumped = tmp_path / "w.terra", tmp_path / "r.toml"
    assert main(["worldgen", "--size", "65", "--seed", "3", "--out", str(store), "--workers", "1",
                 "--dump-recipe", str(dumped), "--no-progress"]) == 0
    with WorldStore.open(store, readonly=True) as s:
        assert s.completeness()[0] == s.completeness()[1]
    recipe = WorldRecipe.from_toml(dumped)
    assert (recipe.size, recipe.seed) == (65, 3)


# -- 5. world sizes: the config's cap and the disk ---------------------------------------

def test_config_size_has_the_cli_cap(tmp_path, capsys):
    config = tmp_path / "huge.toml"
    config.write_text("seed = 1\nsize = 16777217\n")
    refused(["worldgen", "--config", str(config), "--out", str(tmp_path / "w.terra")], capsys,
            "huge.toml: key 'size'", "16777217", "1048577")
    assert not (tmp_path / "w.terra").exists()


class _Usage:
    def __init__(self, free: int) -> None:
        self.total, self.used, self.free = 10 * free, 9 * free, free


def test_store_larger_than_the_free_disk_is_refused_up_front(tmp_path, capsys, monkeypatch):
    import shutil

    seen: list[str] = []

    def disk_usage(path):
        seen.append(str(path))
        return _Usage(50_000)

    monkeypatch.setattr(shutil, "disk_usage", disk_usage)
    out = tmp_path / "new" / "w.terra"
    line = refused(["worldgen", "--size", "129", "--block-size", "64", "--out", str(out),
                    "--no-progress"], capsys, f"--out {out}", "9 blocks of 64x64",
                   "needs about 4.3 MB of disk", "0.05 MB free")
    assert seen == [str(out.parent)] and "Traceback" not in line
    assert not out.exists()


def test_the_largest_world_is_refused_for_its_disk_not_its_recipe(tmp_path, capsys,
                                                                  monkeypatch):
    """At the CLI's own largest size the default recipe's height scale was out of range,
    so the disk check was never reached."""
    import shutil

    monkeypatch.setattr(shutil, "disk_usage", lambda path: _Usage(10**12))
    out = tmp_path / "w.terra"
    refused(["worldgen", "--size", "1048577", "--out", str(out), "--no-progress"], capsys,
            f"--out {out}", "a 1048577x1048577 world", "needs about 2.2 TB of disk",
            "1.0 TB free")
    assert not out.exists()


def test_disk_check_counts_what_a_resumed_store_holds(tmp_path, monkeypatch):
    import shutil

    from game.commands._worldgen_store import store_bytes

    out = tmp_path / "w.terra"
    argv = ["worldgen", "--size", "129", "--block-size", "64", "--out", str(out), "--workers",
            "1", "--no-progress"]
    assert main(argv) == 0
    have = out.stat().st_size
    need = store_bytes(129, 64, "q16")
    assert need > have
    monkeypatch.setattr(shutil, "disk_usage", lambda path: _Usage(int(need - have) + 1))
    assert main(argv) == 0  # resuming needs only what is not there yet
    assert main([*argv, "--overwrite"]) == 2  # a fresh store needs all of it


@pytest.mark.parametrize("index", ["²", "٠", "1_0", "-1"])
def test_snapshot_rng_index_is_ascii(index):
    """'²'.isdigit() is true and int('²') raises ValueError; the entry is named instead."""
    from engine.snapshot import SnapshotError, restore_snapshot, take_snapshot

    app = build_app(0, {"scene": "mesh", "mesh_size": 17}, gl=None, script=None,
                    use_entry_points=False)
    with app:
        app.start()
        state = take_snapshot(app)
        rng = next(k for k in state if k.startswith("app/rng.0."))
        state[rng.replace("rng.0.", f"rng.{index}.")] = state.pop(rng)
        with pytest.raises(SnapshotError, match="unknown entry app/rng"):
            restore_snapshot(app, state)

"""Property-based fuzzing of every parser of user input: the OBJ/MTL importer, the replay
reader, the recipe loader, the number grammar and the CLI argument layer.

The property is the same everywhere: a valid result or a clean `TerraError`, never another
exception type. `make test` runs a few dozen derandomized examples per test; `make fuzz`
runs many random ones (TERRA_FUZZ_EXAMPLES, default 3000 per test).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import os
import tempfile
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from engine.assets.obj import parse_obj
from engine.errors import TerraError
from engine.numbers import parse_float, parse_int
from engine.replay import Recording
from engine.terrain.recipe import WorldRecipe
from engine.world.codec import _HEAD, _MAGIC, BlobError, decode_block
from game.cli import UsageError, build_parser
from game.commands._checks import float_in, int_in

_LONG = "TERRA_FUZZ_EXAMPLES" in os.environ
FUZZ = settings(
    max_examples=int(os.environ.get("TERRA_FUZZ_EXAMPLES", "30")),
    deadline=None,
    derandomize=not _LONG,  # `make test` is repeatable; `make fuzz` explores
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                           HealthCheck.filter_too_much],
)

# -- tokens that tend to break parsers ------------------------------------------------------
_NUMBERS = st.sampled_from(["0", "1", "-1", "0.5", "1e308", "1e999", "-1e999", "nan", "inf",
                            "-inf", "1e-320", "99999999999999999999", "3.", ".5", "+2", "0x10",
                            "1_0", "", "abc", "-0", "2147483648", "-9223372036854775809"])
_WORDS = st.text(alphabet=st.characters(codec="utf-8", exclude_categories=("Cs",)),
                 max_size=12)
_TOKEN = st.one_of(_NUMBERS, _WORDS, st.sampled_from(["/", "//", "1/2", "1//3", "1/2/3", "-1/-1",
                                                      "\\", "#", '"', "a b.mtl", "..", "/etc"]))


def _line(keywords: list[str]) -> st.SearchStrategy[str]:
    return st.builds(lambda kw, toks: " ".join([kw, *toks]), st.sampled_from(keywords),
                     st.lists(_TOKEN, max_size=8))


_OBJ_KW = ["v", "vt", "vn", "f", "usemtl", "mtllib", "s", "o", "g", "l", "p", "vp", "curv",
           "zap", "#", "f", "f", "v", "v"]
_MTL_KW = ["newmtl", "Ka", "Kd", "Ks", "Ke", "Ns", "Ni", "d", "Tr", "illum", "map_Kd", "map_Bump",
           "bump", "-o", "Tf", "sharpness", "foo"]
_SEPS = st.sampled_from(["\n", "\r\n", "\r", " \\\n", "\t\n"])


def _text(keywords: list[str]) -> st.SearchStrategy[str]:
    return st.builds(lambda lines, sep: sep.join(lines), st.lists(_line(keywords), max_size=30),
                     _SEPS)


@pytest.fixture(scope="module")
def model_dir():
    with tempfile.TemporaryDirectory() as d:
        yield Path(d)


def _load(data: bytes, folder: Path) -> None:
    try:
        model = parse_obj(data, "f.obj", folder, folder)
    except TerraError:
        return
    for part in model.parts:  # a result must be drawable: indices inside the vertex array
        assert part.indices.size == 0 or int(part.indices.max()) < len(part.vertices)


@FUZZ
@given(st.binary(max_size=2000))
def test_obj_random_bytes(model_dir, data):
    _load(data, model_dir)


@FUZZ
@given(_text(_OBJ_KW))
def test_obj_structured_lines(model_dir, text):
    _load(text.encode("utf-8", "surrogatepass"), model_dir)


@FUZZ
@given(_text(_MTL_KW), st.binary(max_size=300))
def test_mtl_through_an_obj(model_dir, mtl_text, mtl_bytes):
    (model_dir / "a.mtl").write_text(mtl_text, encoding="utf-8")
    (model_dir / "b.mtl").write_bytes(mtl_bytes)
    obj = "mtllib a.mtl b.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n"
    _load(obj.encode(), model_dir)


# -- replay ---------------------------------------------------------------------------------
_REPLAY_LINE = st.one_of(
    st.builds(lambda v: f"seed {v}", _NUMBERS),
    st.builds(lambda v: f"ticks {v}", _NUMBERS),
    st.builds(lambda v: f"hash-every {v}", _NUMBERS),
    st.builds(lambda v: f"config {v}", st.sampled_from(
        ['{"scene": "mesh"}', "[]", "{", '{"world_size": 1e9}', '{"mods": ["x.py"]}',
         '{"mods": [{"name": "m", "sha256": "00"}]}', '{"time_of_day": NaN}', "null",
         '{"ring": -1}', '{"spacing": "2"}', "[" * 5000])),
    st.builds(lambda t, toks: " ".join(["e", t, *toks]), _NUMBERS,
              st.lists(st.one_of(st.sampled_from(["key", "move", "W", "press", "release"]),
                                 _TOKEN), max_size=4)),
    st.builds(lambda t, toks: " ".join(["h", t, *toks]), _NUMBERS,
              st.lists(st.sampled_from(["camera=ab", "x", "=", "a=b=c"]), max_size=3)),
    _line(["end", "zz", ""]),
)


@FUZZ
@given(st.lists(_REPLAY_LINE, max_size=25), st.booleans())
def test_replay_reader(lines, with_magic):
    text = "\n".join((["terra-replay 1"] if with_magic else []) + lines) + "\n"
    try:
        rec = Recording.loads(text, "f.replay")
    except TerraError:
        return
    assert 0 <= rec.ticks and rec.hash_every >= 1
    Recording.loads(rec.dumps(), "again")  # what it read, it can write and read back


@FUZZ
@given(st.text(max_size=500))
def test_replay_random_text(text):
    with contextlib.suppress(TerraError):
        Recording.loads("terra-replay 1\n" + text, "f.replay")


# -- recipe ---------------------------------------------------------------------------------
_VALUES = st.one_of(
    st.integers(min_value=-2**70, max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(), st.text(max_size=8),
    st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), max_size=3),
)
_KEYS = ["seed", "size", "method", "spacing", "height_scale", "sea_level", "wavelength",
         "octaves", "jitter", "base", "macro", "ds_roughness", "bogus"]
_SPEC_KEYS = ["x", "z", "range", "height", "kind", "roughness", "radius", "depth", "start", "end",
              "width", "wiggle", "midpoints", "dune_map", "level", "shore"]


@FUZZ
@given(st.dictionaries(st.sampled_from(_KEYS), _VALUES, max_size=8),
       st.dictionaries(st.sampled_from(["mountains", "deserts", "lakes", "rivers"]),
                       st.lists(st.dictionaries(st.sampled_from(_SPEC_KEYS), _VALUES,
                                                max_size=6), max_size=3), max_size=2),
       st.booleans())
def test_recipe_from_dict(top, specs, base):
    data = ({"seed": 1, "size": 65} if base else {}) | top | specs
    try:
        recipe = WorldRecipe.from_dict(data, "f.toml")
    except TerraError:
        return
    assert WorldRecipe.from_text(recipe.to_toml(), "again") == recipe  # round trip


@FUZZ
@given(st.text(max_size=400))
def test_recipe_random_toml(text):
    with contextlib.suppress(TerraError):
        WorldRecipe.from_text("seed = 1\nsize = 65\n" + text, "f.toml")


# -- world store blocks ---------------------------------------------------------------------
@FUZZ
@given(st.integers(0, 3), st.integers(0, 255), st.one_of(st.just(8), st.integers(0, 65535)),
       st.integers(-2, 2), st.floats(allow_nan=True, allow_infinity=True),
       st.floats(allow_nan=True, allow_infinity=True),
       st.one_of(st.binary(max_size=400), st.binary(max_size=200).map(zlib.compress),
                 # exactly one 8 x 8 block's payload, q16 (5 B/vertex) or f32 (9 B/vertex)
                 st.binary(min_size=320, max_size=320).map(zlib.compress),
                 st.binary(min_size=576, max_size=576).map(zlib.compress)))
def test_block_decoder(cid, level, n, bx, hmin, hstep, payload):
    """Any blob a damaged store can hold decodes to a block or raises `BlobError`."""
    blob = _HEAD.pack(_MAGIC, cid, level, n, bx, 0, hmin, hstep) + payload
    try:
        block = decode_block(blob, expect=(bx, 0), expect_size=8)
    except BlobError:
        return
    assert block.height.shape == (8, 8) and np.isfinite(block.height).all()


# -- the CLI argument layer -----------------------------------------------------------------
_PARSER = build_parser()


Parsers = dict[tuple[str, ...], argparse.ArgumentParser]


def _subparsers(p: argparse.ArgumentParser, prefix: list[str]) -> Parsers:
    out = {tuple(prefix): p}
    for action in p._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sp in action.choices.items():
                out.update(_subparsers(sp, [*prefix, name]))
    return out


_COMMANDS = _subparsers(_PARSER, [])
_OPTIONS = {cmd: [s for a in p._actions for s in a.option_strings
                  if s not in ("-h", "--help", "--version")]
            for cmd, p in _COMMANDS.items()}
_ARG_VALUES = st.one_of(_NUMBERS, _TOKEN, st.sampled_from(
    ["640x360", "0x0", "8x8", "99999x1", "flyover", "world", "mesh", "sorted", "q16",
     "tcp://host:1", "x.png", "x.mp4", "/proc/x", "dambreak", "info", "build"]))


@FUZZ
@given(st.sampled_from(sorted(_COMMANDS)), st.data())
def test_cli_argument_layer(command, data):
    opts = _OPTIONS[command]
    argv = list(command)
    for _ in range(data.draw(st.integers(0, 6))):
        if opts and data.draw(st.booleans()):
            argv.append(data.draw(st.sampled_from(opts)))
        argv.append(data.draw(_ARG_VALUES))
    try:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            _PARSER.parse_args(argv)
    except UsageError as exc:
        assert exc.prog.startswith("terra") and str(exc)
    except SystemExit as exc:  # only help and version exit, and with status 0
        assert exc.code == 0


# -- the number grammar ---------------------------------------------------------------------
_ODD_CHAR = st.one_of(st.just("_"), st.characters(categories=["Nd"]).filter(
    lambda c: c not in "0123456789"))
_NUMBERISH = st.text(alphabet="0123456789+-.eE_", max_size=12)
_AROUND = st.one_of(_NUMBERISH, st.text(max_size=6))  # near-numbers, and anything at all


@FUZZ
@given(_AROUND, _ODD_CHAR, _AROUND)
def test_number_parser_refuses_odd_digits(before, odd, after):
    """Any text with an underscore or a non-ASCII digit is refused, as an int and as a float."""
    text = before + odd + after
    for parse in (parse_int, parse_float, lambda t: parse_float(t, nonfinite=True),
                  int_in(-(10**30), 10**30), float_in(-1e300, 1e300)):
        with pytest.raises((ValueError, argparse.ArgumentTypeError)):
            parse(text)


@FUZZ
@given(st.integers(-(10**40), 10**40), st.floats(allow_nan=False, allow_infinity=False),
       st.sampled_from(["{!r}", "{:e}", "{:.17g}", "{:+.3E}", "{:f}"]))
def test_number_parser_round_trips_ascii(n, x, fmt):
    """Every ASCII-formatted int and float reads back as the same value (what the CLI takes)."""
    assert parse_int(str(n)) == n and parse_int(f"{n:+d}") == n
    assert int_in(-(10**40), 10**40)(str(n)) == n
    text = fmt.format(x)
    assert parse_float(text) == float(text)
    assert parse_float(repr(x)) == x and float_in(-math.inf, math.inf)(repr(x)) == x


@FUZZ
@given(st.text(alphabet="0123456789+-.eE", max_size=10))
def test_number_parser_is_pythons_on_ascii(text):
    """On plain ASCII number characters the grammar is exactly Python's int() and float()."""
    for ours, python in ((parse_int, lambda t: int(t, 10)), (parse_float, float)):
        try:
            expected = python(text)
        except ValueError:
            with pytest.raises(ValueError):
                ours(text)
        else:
            assert ours(text) == expected


# -- world store headers --------------------------------------------------------------------
_META_VALUES = st.one_of(_NUMBERS, st.sampled_from(["q16", "f32", "png", "{}", "[]", "null",
                                                    '{"a": 1}', "1" * 40, "NaN", "-0.0"]))


@pytest.fixture(scope="module")
def store_template(tmp_path_factory):
    from engine.world.store import WorldStore

    path = tmp_path_factory.mktemp("store") / "t.terra"
    with WorldStore.create(path, size=64, block_size=32) as s:
        from engine.world.block import filled_block

        s.write_blocks([filled_block(bx, bz, 32, 1.0) for bx in range(2) for bz in range(2)])
        s.set_meta("worldgen_complete", 1)
        s.checkpoint()
    return path.read_bytes()


@FUZZ
@given(st.dictionaries(st.sampled_from(["size", "block_size", "seed", "codec", "base_height",
                                        "recipe", "format_version", "worldgen_complete"]),
                       _META_VALUES, max_size=4),
       st.lists(st.integers(0, 5), max_size=3), st.booleans())
def test_store_with_damaged_header(store_template, meta, deleted, drop_crc):
    """A store whose header or rows were edited opens and verifies, or raises a TerraError
    (`drop_crc`: a store from before header checksums, so the edit is not caught by it)."""
    import sqlite3

    from engine.world.store import WorldStore

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "t.terra"
        path.write_bytes(store_template)
        con = sqlite3.connect(path)
        con.executemany("UPDATE meta SET value = ? WHERE key = ?", [(v, k) for k, v in meta.items()])
        con.executemany("DELETE FROM blocks WHERE id = ?", [(i,) for i in deleted])
        if drop_crc:
            con.execute("DELETE FROM meta WHERE key = 'header_crc'")
        con.commit()
        con.close()
        try:
            with WorldStore.open(path, readonly=True) as s:
                s.completeness()
                s.verify()
                s.read_block(0, 0)
        except TerraError:
            pass


# -- world store metadata: bounded allocation ------------------------------------------------
_HEADER_VALUES = st.one_of(
    _META_VALUES,
    st.integers(-2, 2**70).map(str),
    st.sampled_from(["16777217", "16777216", "1048577", "4097", "65", "33", "8192", "4096",
                     "256", "16", "8", "7", "0"]),
)


def _huge_recipe() -> str:
    import json

    from engine.terrain.placement import default_recipe

    return json.dumps(default_recipe(65, 1).to_dict() | {"size": (1 << 24) + 1}, sort_keys=True)


_HUGE_RECIPE = _huge_recipe()


@pytest.fixture(scope="module")
def lake_store_template(tmp_path_factory):
    """A small generated world whose recipe has lakes and a river (dense maps are made)."""
    from engine.terrain.placement import default_recipe
    from engine.world.tiled_gen import generate_into_store

    path = tmp_path_factory.mktemp("lakes") / "t.terra"
    generate_into_store(path, 65, recipe=default_recipe(65, 1), seed=1, block_size=16,
                        tile_blocks=2, workers=1, progress=False)
    return path.read_bytes()


@FUZZ
@given(st.dictionaries(st.sampled_from(["size", "block_size", "seed", "codec", "base_height",
                                        "recipe", "format_version", "worldgen_complete",
                                        "header_crc"]),
                       _HEADER_VALUES, max_size=4),
       st.booleans())
@example({"size": "16777217"}, True)  # a 256 TiB height map, from a store with no checksum
@example({"size": "16777217", "recipe": _HUGE_RECIPE}, True)  # recipe and header agree
@example({"block_size": "8192"}, True)
def test_world_header_never_allocates_past_a_bound(lake_store_template, meta, drop_crc):
    """Random header values: a clean refusal or a valid open, never a traceback or an
    allocation past what memory allows (here: 256 MiB)."""
    import sqlite3
    import tracemalloc
    from unittest import mock

    from engine.world.store import WorldStore
    from game.scene import store_water_and_cameras

    bound = 256 << 20
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "t.terra"
        path.write_bytes(lake_store_template)
        con = sqlite3.connect(path)
        con.executemany("INSERT OR REPLACE INTO meta VALUES (?, ?)",
                        [(k, v) for k, v in meta.items()])
        if drop_crc:
            con.execute("DELETE FROM meta WHERE key = 'header_crc'")
        con.commit()
        con.close()
        tracemalloc.start()
        try:
            with mock.patch("game.commands._checks.available_memory", return_value=bound), \
                    WorldStore.open(path, readonly=True) as s:
                s.verify()
                store_water_and_cameras(s)
        except TerraError:
            pass
        finally:
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
        assert peak < 2 * bound

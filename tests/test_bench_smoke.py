"""Every benchmark in bench/ still runs: `python bench/bench_x.py --smoke` (tiny sizes, one
repetition, the same code paths) exits 0 and prints figures. A new bench_*.py is picked up
by the glob. A bench whose peer libraries are missing skips them and says so."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCHES = sorted((ROOT / "bench").glob("bench_*.py"))
NEEDS_OPENCL = {"bench_sph", "bench_sph_scale", "bench_water"}  # the rest never build a kernel
FIGURE = re.compile(r"\d+\.\d+")  # a measured figure: every bench prints decimals


def _run(argv: list[str]) -> subprocess.CompletedProcess[str]:
    """Run from the checkout's root with this checkout first on the import path."""
    path = os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])
    return subprocess.run([sys.executable, *argv], cwd=ROOT, capture_output=True, text=True,
                          env=dict(os.environ, PYTHONPATH=path), timeout=600)


def test_benches_are_found():
    assert len(BENCHES) >= 12, [b.name for b in BENCHES]


@pytest.mark.slow  # about a minute for all of them; `make test` runs it, `make test-fast` not
@pytest.mark.gl
@pytest.mark.parametrize("bench", [pytest.param(b, marks=[pytest.mark.opencl] * (b.stem in NEEDS_OPENCL))
                                   for b in BENCHES], ids=[b.stem for b in BENCHES])
def test_bench_smoke_runs_and_prints_figures(bench: Path):
    r = _run([str(bench), "--smoke"])
    assert r.returncode == 0, f"{bench.name} --smoke exited {r.returncode}:\n{r.stderr[-3000:]}"
    lines = r.stdout.splitlines()
    assert lines and lines[0].startswith(f"smoke run of {bench.name}"), r.stdout[:500]
    assert any(FIGURE.search(line) for line in lines[1:]), f"no figures:\n{r.stdout[-2000:]}"


def test_missing_peer_is_skipped_with_the_extra_named():
    """bench_obj with trimesh and pywavefront unimportable still times terra's importer."""
    script = ROOT / "bench" / "bench_obj.py"
    code = ("import runpy, sys\n"
            "sys.modules['trimesh'] = sys.modules['pywavefront'] = None\n"
            f"sys.path.insert(0, {str(script.parent)!r})\n"
            f"sys.argv = [{str(script)!r}, '--smoke']\n"
            f"runpy.run_path({str(script)!r}, run_name='__main__')\n")
    r = _run(["-c", code])
    assert r.returncode == 0, r.stderr[-3000:]
    for peer in ("trimesh", "pywavefront"):
        assert f"{peer}: skipped, not installed" in r.stdout and "terra[bench]" in r.stdout
        assert not re.search(rf"^{peer}\s+median", r.stdout, re.M)
    assert re.search(r"^terra\s+median\s+\d+\.\d+ s", r.stdout, re.M), r.stdout


def _common():  # type: ignore[no-untyped-def]
    """bench/common.py, which the benches import as a sibling module."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("bench_common", ROOT / "bench" / "common.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _parser():  # type: ignore[no-untyped-def]
    import argparse

    ap = argparse.ArgumentParser(prog="bench_x.py")
    ap.add_argument("--size", type=int, default=4097)
    ap.add_argument("--repeats", type=int, default=5)
    return ap


def test_smoke_sets_the_tiny_defaults_and_given_arguments_win(capsys):
    parse_args = _common().parse_args
    full = parse_args(_parser(), {"size": 129, "repeats": 1}, [])
    assert (full.smoke, full.size, full.repeats) == (False, 4097, 5)
    smoke = parse_args(_parser(), {"size": 129, "repeats": 1}, ["--smoke"])
    assert (smoke.smoke, smoke.size, smoke.repeats) == (True, 129, 1)
    given = parse_args(_parser(), {"size": 129, "repeats": 1}, ["--repeats", "3", "--smoke"])
    assert (given.size, given.repeats) == (129, 3)
    assert capsys.readouterr().out.count("smoke run of bench_x.py") == 2


def test_smoke_values_for_a_missing_argument_are_refused():
    """A renamed argument would otherwise leave the smoke run at its full size."""
    with pytest.raises(ValueError, match="lacks: frames"):
        _common().parse_args(_parser(), {"size": 129, "frames": 1}, ["--smoke"])

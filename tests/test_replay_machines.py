"""Replays across machines: the header names the engine version, the SPH's OpenCL device and
numpy's CPU features; a divergence says where the recording and the verifying run differ."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import engine.machine as machine
from engine.machine import Machine, machine_difference, numpy_features, this_machine
from engine.replay import Recording, ReplayError
from game.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_header_fields_round_trip_and_old_files_read_as_unknown():
    rec = Recording(seed=3, config={}, ticks=1, hashes={0: {"camera": "ab"}},
                    machine=Machine("0.1.0", "dev, vendor, OpenCL 3.0, driver 1", "2.4.6 X86_V2"))
    text = rec.dumps()
    assert text.splitlines()[1:4] == ["engine 0.1.0", "opencl dev, vendor, OpenCL 3.0, driver 1",
                                      "numpy 2.4.6 X86_V2"]
    back = Recording.loads(text)
    assert back.machine == rec.machine and not back.modified
    old = Recording(seed=3, config={}, ticks=1, hashes={0: {"camera": "ab"}}).dumps()
    old = old.replace("terra-replay 2", "terra-replay 1")  # version 1: no machine lines
    assert Recording.loads(old).machine == Machine(None, None, None)


@pytest.mark.parametrize("line", ["engine ", "opencl " + "x" * 1001, "numpy a\tb"])
def test_bad_machine_lines_are_refused(line):
    text = f"terra-replay 2\n{line}\nseed 0\nticks 0\nend 0 0\n"
    with pytest.raises(ReplayError, match=r"replay:2: malformed line"):
        Recording.loads(text)


def test_difference_names_only_the_fields_that_differ():
    a = Machine("0.1.0", "pthread-cpu", "2.4.6 X86_V2 X86_V3")
    assert machine_difference(a, a) == ""
    b = Machine("0.1.0", "basic-cpu", "2.4.6 X86_V2 X86_V3")
    assert machine_difference(a, b) == ("recorded on OpenCL device pthread-cpu, "
                                        "verified on OpenCL device basic-cpu")
    gpu = Machine("0.1.0", "dev-a, vendor, OpenCL 3.0 X, driver 1, platform P", a.numpy)
    other = Machine("0.1.0", "dev-b, vendor, OpenCL 3.0 Y, driver 1, platform P", a.numpy)
    assert machine_difference(gpu, other) == ("recorded on OpenCL device dev-a, OpenCL 3.0 X, "
                                              "verified on OpenCL device dev-b, OpenCL 3.0 Y")
    unknown = machine_difference(Machine(), b)
    assert unknown.startswith("recorded on terra unknown and OpenCL device unknown and numpy "
                              "unknown, verified on terra 0.1.0")


def test_numpy_features_name_the_disabled_ones(monkeypatch):
    monkeypatch.delenv("NPY_DISABLE_CPU_FEATURES", raising=False)
    plain = numpy_features()
    assert "NPY_DISABLE_CPU_FEATURES" not in plain and plain.split()[0].count(".") >= 1
    monkeypatch.setenv("NPY_DISABLE_CPU_FEATURES", "X86_V3,AVX512F")
    assert numpy_features().endswith(" NPY_DISABLE_CPU_FEATURES=X86_V3 AVX512F")


def _record_mesh(tmp_path: Path) -> Path:
    out = tmp_path / "m.replay"
    assert main(["record", "--ticks", "6", "--scene", "mesh", "--out", str(out)]) == 0
    return out


def test_recording_keeps_this_machine(tmp_path, capsys):
    rec = Recording.load(_record_mesh(tmp_path))
    here = this_machine()
    assert rec.machine.engine == here.engine and rec.machine.numpy == here.numpy
    assert rec.machine.opencl == machine.NO_OPENCL  # the mesh scene has no SPH water


def test_divergence_on_another_engine_version_names_both_versions(tmp_path, capsys):
    path = _record_mesh(tmp_path)
    rec = Recording.load(path)
    rec.machine = Machine("0.0.1", rec.machine.opencl, rec.machine.numpy)
    rec.hashes[3]["camera"] = "0" * 16  # as if the older engine had moved the camera otherwise
    rec.save(path)
    capsys.readouterr()
    assert main(["replay", str(path), "--verify"]) == 1
    err = capsys.readouterr().err
    running = machine.engine_version()
    assert f"recorded on terra 0.0.1, verified on terra {running}: the hashes may differ" in err
    assert (f"replay diverges at tick 3: camera (recorded {'0' * 16}, replayed "
            in err)
    last = err.strip().splitlines()[-1]
    assert last.endswith(f"; recorded on terra 0.0.1, verified on terra {running}")


def test_another_engine_version_still_verifies(tmp_path, capsys, monkeypatch):
    path = _record_mesh(tmp_path)
    recorded = Recording.load(path).machine.engine
    monkeypatch.setattr(machine, "engine_version", lambda: "9.9.9")
    capsys.readouterr()
    assert main(["replay", str(path), "--verify"]) == 0
    out, err = capsys.readouterr()
    assert f"recorded on terra {recorded}, verified on terra 9.9.9" in err
    assert out.strip().endswith(f"6 hash checks match (recorded on terra {recorded}, "
                                "verified on terra 9.9.9)")


# --- one recording, verified with another PoCL device and other numpy kernels -----------

# a small demo world (257 samples a side, 256 water particles) keeps both runs short; the
# config, world size included, travels in the replay file
RECORD = """
import sys
from game.scene import DEFAULT_CONFIG
DEFAULT_CONFIG.update(world_size=257, clipmap_n=31, clipmap_levels=2)
from game.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _env(cache: Path, pocl: str, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("NPY_DISABLE_CPU_FEATURES", "TERRA_CL_DEVICE", "POCL_DEVICES")}
    # each run generates its own demo world, under its own numpy kernels
    env.update(XDG_CACHE_HOME=str(cache), POCL_DEVICES=pocl, PYTHONPATH=str(ROOT), **extra)
    return env


def _run(args: list[str], env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=600)


def _device_name(env: dict[str, str]) -> str:
    probe = _run(["-c", "from engine.gpu.cl import create_cl_context; "
                        "print(create_cl_context().name)"], env)
    return probe.stdout.strip() if probe.returncode == 0 else ""


def _a_dispatched_feature() -> str | None:
    """A numpy dispatch target this CPU has (so disabling it changes the kernels numpy runs)."""
    try:
        from numpy._core import _multiarray_umath as umath
    except ImportError:
        return None
    return next((f for f in umath.__cpu_dispatch__ if umath.__cpu_features__.get(f)), None)


@pytest.mark.slow
@pytest.mark.opencl
def test_replay_recorded_on_one_device_verifies_on_another(tmp_path):
    feature = _a_dispatched_feature()
    rec_env = _env(tmp_path / "cache-a", "pthread")
    ver_env = _env(tmp_path / "cache-b", "basic", NPY_DISABLE_CPU_FEATURES=feature or "")
    names = _device_name(rec_env), _device_name(ver_env)
    if not (names[0].startswith("pthread") and names[1].startswith("basic")) or feature is None:
        pytest.skip(f"needs PoCL's pthread and basic devices and a numpy dispatch feature "
                    f"(devices {names}, feature {feature})")
    out = tmp_path / "cross.replay"
    made = _run(["-c", RECORD, "record", "--ticks", "4", "--set", "sph.particles=256",
                 "--out", str(out)], rec_env)
    assert made.returncode == 0, made.stderr
    rec = Recording.load(out)
    assert all("sph" in h for h in rec.hashes.values())  # the water ran and is hashed
    assert rec.machine.opencl.startswith(names[0]) and "NPY" not in rec.machine.numpy
    checked = _run(["-m", "game", "replay", str(out), "--verify"], ver_env)
    assert checked.returncode == 0, checked.stderr
    line = checked.stdout.strip().splitlines()[-1]
    assert line.startswith("replay verified: 4 ticks, 4 hash checks match (recorded on OpenCL "
                           f"device {names[0]}")
    assert f"verified on OpenCL device {names[1]}" in line
    assert f"NPY_DISABLE_CPU_FEATURES={feature})" in line


def test_old_replay_verifies_and_its_divergence_says_unknown(tmp_path, capsys):
    """A format 1 file (no machine lines, its own checksum) verifies; a divergence in it says
    the recording's machine is unknown."""
    from engine.replay import _checksum

    path = _record_mesh(tmp_path)
    rec = Recording.load(path)

    def write_v1(r: Recording) -> None:
        r.machine = Machine()
        body = r.dumps().rsplit("end ", 1)[0].replace("terra-replay 2\n", "terra-replay 1\n", 1)
        path.write_text(body + f"end {len(r.hashes)} {_checksum(body)}\n")

    write_v1(rec)
    assert not Recording.load(path).modified
    capsys.readouterr()
    assert main(["replay", str(path), "--verify"]) == 0
    out, err = capsys.readouterr()
    assert "6 hash checks match (recorded on terra unknown and OpenCL device unknown" in out
    assert "may differ" not in err  # an unknown version is not named as another one
    rec.hashes[2]["sun"] = "f" * 16
    write_v1(rec)
    assert main(["replay", str(path), "--verify"]) == 1
    assert "replay diverges at tick 2: sun" in capsys.readouterr().err

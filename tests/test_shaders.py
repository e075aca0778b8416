"""Shader loading: #include, defines, errors with the original file and line, no fixed units."""

import re

import pytest

from engine.gpu.program import load_program
from engine.gpu.shaders import ShaderError, preprocess
from engine.paths import SHADERS


def write(tmp_path, name, text):
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def test_include_and_defines(tmp_path):
    write(tmp_path, "lib/a.glsl", "float a() { return A_VALUE; }\n")
    write(tmp_path, "main.frag", '#include "lib/a.glsl"\nout vec4 c;\nvoid main() { c = vec4(a()); }\n')
    src = preprocess("main.frag", {"A_VALUE": 2.0}, root=tmp_path)
    assert src.text.startswith("#version 330 core\n#define A_VALUE 2.0")
    assert "float a()" in src.text
    assert src.files == [f"{tmp_path.resolve()}/main.frag", f"{tmp_path.resolve()}/lib/a.glsl"]


def test_include_cycle_and_missing(tmp_path):
    write(tmp_path, "a.glsl", '#include "b.glsl"\n')
    write(tmp_path, "b.glsl", '#include "a.glsl"\n')
    with pytest.raises(ShaderError, match="cycle"):
        preprocess("a.glsl", root=tmp_path)
    write(tmp_path, "c.glsl", '\n#include "nope.glsl"\n')
    with pytest.raises(ShaderError, match=r"/c.glsl: cannot find nope.glsl in .* or shaders/"):
        preprocess("c.glsl", root=tmp_path)


@pytest.mark.gl
def test_compile_error_names_included_file_and_line(gl_ctx, tmp_path):
    write(tmp_path, "lib/broken.glsl",
          "float ok() { return 1.0; }\nfloat bad() { return undefined_thing; }\n")
    write(tmp_path, "x.frag", 'out vec4 c;\n#include "lib/broken.glsl"\nvoid main() { c = vec4(ok()); }\n')
    write(tmp_path, "x.vert", "void main() { gl_Position = vec4(0.0); }\n")
    with pytest.raises(ShaderError) as err:
        load_program(gl_ctx, "x.vert", "x.frag", root=tmp_path)
    assert f"{tmp_path.resolve()}/lib/broken.glsl:2:" in str(err.value)


@pytest.mark.gl
def test_every_shipped_shader_compiles(gl_ctx):
    from engine.gpu.fullscreen import FullscreenProgram
    from engine.terrain.clipmap.splat import material_defines
    from systems.sky import IRRADIANCE_MAP_SIZE, aerial_defines

    # the constants features inject themselves (the shared layouts come from the loader)
    defines = {"ARRAY": 0, "IRRADIANCE_MAP_SIZE": IRRADIANCE_MAP_SIZE, **material_defines(),
               **aerial_defines()}
    for frag in sorted(SHADERS.rglob("*.frag")):
        rel = frag.relative_to(SHADERS).as_posix()
        vert = frag.with_suffix(".vert")
        if vert.exists():
            load_program(gl_ctx, vert.relative_to(SHADERS).as_posix(), rel, defines).release()
        else:
            FullscreenProgram(gl_ctx, rel, defines).release()


def test_no_shader_hard_codes_a_texture_unit():
    pattern = re.compile(r"layout\s*\([^)]*binding\s*=")
    offenders = [p for p in SHADERS.rglob("*") if p.is_file() and pattern.search(p.read_text())]
    assert offenders == []


@pytest.mark.gl
def test_error_in_fragment_mentioning_vertex_names_the_fragment_file(gl_ctx, tmp_path):
    write(tmp_path, "v.vert", "out vec3 vertex_normal;\nvoid main() { gl_Position = vec4(0.0); }\n")
    write(tmp_path, "f.frag", "out vec4 c;\n\nvoid main() { c = vec4(vertex_colour); }\n")
    with pytest.raises(ShaderError) as err:
        load_program(gl_ctx, "v.vert", "f.frag", root=tmp_path)
    assert f"{tmp_path.resolve()}/f.frag:3:" in str(err.value) and "v.vert:" not in str(err.value)


def test_a_shader_beside_a_mod_includes_the_engines_common_code(tmp_path):
    write(tmp_path, "my_effect.frag", '#include "common/gbuffer.glsl"\nvoid main() {}\n')
    src = preprocess("my_effect.frag", root=tmp_path)
    assert src.files[0] == f"{tmp_path.resolve()}/my_effect.frag"
    assert src.files[1] == "shaders/common/gbuffer.glsl"
    assert preprocess("common/gbuffer.glsl", root=tmp_path).files == [
        "shaders/common/gbuffer.glsl"]

"""The README's mod example loads beside the shipped mods and draws."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from game.scene import build_app

README = Path(__file__).resolve().parent.parent / "README.md"
SHIPPED = Path(__file__).resolve().parent.parent / "game" / "mods"
WIND_FRAG = """in vec2 v_uv;
uniform sampler2D t_source;
uniform float u_strength;
out vec4 o_colour;
void main() { o_colour = texture(t_source, v_uv + vec2(0.001 * u_strength, 0.0)); }
"""


@pytest.mark.gl
def test_readme_mod_loads_with_the_shipped_mods(gl_ctx, tmp_path):
    section = README.read_text().split("## Writing a mod", 1)[1]
    code = re.findall(r"```python\n(.*?)```", section, re.S)[0]
    (tmp_path / "wind.py").write_text(code)
    (tmp_path / "wind.frag").write_text(WIND_FRAG)
    mods = [str(tmp_path / "wind.py"), str(SHIPPED / "vignette.py"),
            str(SHIPPED / "heat_haze.py")]
    app = build_app(0, {"scene": "mesh", "mesh_size": 33}, gl=gl_ctx, size=(64, 36),
                    script=None, mods=mods, use_entry_points=False)
    try:
        app.start()
        app.run_ticks(2)
        app.frame(0.0)
        assert not app.mod_reports, app.mod_reports
        hdr_chain = [p.name for p in app.compiled.passes
                     if p.name in ("bloom.apply", "heat_haze", "wind", "vignette")]
        assert hdr_chain.index("heat_haze") < hdr_chain.index("vignette")
        assert "wind" in hdr_chain and any(s.name == "wind" for s in app.order)
    finally:
        app.close()

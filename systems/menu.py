"""The graphics menu and the HUD (report 3.2.2): Dear ImGui overlays drawn into `ldr`.

`MenuModel` is the menu without ImGui: one section per settings group built from the
settings registry (its `enabled` toggle first, then a slider per numeric setting with
its range, a choice box per setting with choices), the scene controls (time of day,
camera speed) and the buffer-view tab (any texture of the compiled graph, picked live).
Everything it changes goes through `app.settings.set` (which recompiles the graph when a
feature is switched) or `show_buffers`; tests drive it directly.

`ui.menu` (feature `menu`, F1) draws the model with ImGui; `ui.hud` (feature `hud`, F2)
shows fps, frame time, the last frame's draw calls, triangles and binds, and its per-pass
times from the profiler; both show the
errors of shaders and mods that failed to reload (`reload_errors`). Both run
headless (`terra render --menu --hud`). `MenuSystem` applies the scene controls to the
sun and the camera and turns F1/F2 presses into the two settings.
"""

from __future__ import annotations

import collections
import time
from dataclasses import dataclass, field
from typing import Any

import esper
import moderngl

from engine.app import App
from engine.components import Camera, InputState, Sun
from engine.gpu.draw_stats import DrawCounts
from engine.gpu.handles import LDR
from engine.gpu.pass_context import PassContext
from engine.gpu.resources import PassState, Stage, UiSlot, Write
from engine.schedule import Phase, System
from engine.settings import SettingsError, SettingsGroup, setting
from systems.ui import BufferView, show_buffers, view_tiles, viewable

__all__ = ["MenuSettings", "HudSettings", "MenuModel", "Widget", "SceneControls", "MenuSystem",
           "FrameStats", "UiInput", "menu", "reload_errors", "submitted_lines", "rate_line"]


@dataclass(slots=True)
class MenuSettings(SettingsGroup):
    """The graphics menu's switch (F1)."""

    group = "menu"
    enabled: bool = setting(False, "show the graphics menu (F1)")


@dataclass(slots=True)
class HudSettings(SettingsGroup):
    """The HUD's switch (F2)."""

    group = "hud"
    enabled: bool = setting(False, "show fps, frame time and per-pass times (F2)")


@dataclass(frozen=True, slots=True)
class Widget:
    """One control of the menu: which setting, what kind, its bounds or choices."""

    key: str
    kind: str  # "toggle", "float", "int", "choice" or "text"
    label: str
    value: Any
    range: tuple[float, float] | None = None
    choices: tuple[str, ...] | None = None
    help: str = ""


@dataclass(slots=True)
class SceneControls:
    """The menu's scene controls: values shown, changes waiting for the next tick."""

    time_of_day: float = 0.0
    camera_speed: float = 0.0
    set_time_of_day: float | None = None
    set_camera_speed: float | None = None


@dataclass(slots=True)
class FrameStats:
    """Recent frame times (s), for the HUD and the window title."""

    times: collections.deque = field(default_factory=lambda: collections.deque(maxlen=120))
    last: float | None = None

    def tick(self, now: float) -> None:
        """Record a frame ending at `now` (perf_counter seconds)."""
        if self.last is not None:
            self.times.append(now - self.last)
        self.last = now

    @property
    def frame_ms(self) -> float:
        """Mean frame time over the recent frames, ms (0 before two frames)."""
        return 1e3 * sum(self.times) / len(self.times) if self.times else 0.0

    @property
    def fps(self) -> float:
        """Frames per second over the recent frames."""
        return 1e3 / self.frame_ms if self.frame_ms > 0 else 0.0


@dataclass(slots=True)
class UiInput:
    """Mouse state for ImGui, set by the window (none headless)."""

    pos: tuple[float, float] = (-1.0, -1.0)
    down: tuple[bool, bool, bool] = (False, False, False)
    wheel: float = 0.0


HIDDEN_GROUPS = ("menu", "hud", "buffer_view")


class MenuModel:
    """The menu's content and actions, independent of ImGui."""

    def __init__(self, app: App, view: BufferView, scene: SceneControls) -> None:
        self.app = app
        self.view = view
        self.scene = scene
        self.warning: str | None = None  # the last change the settings refused

    def sections(self) -> list[tuple[str, list[Widget]]]:
        """One (group, widgets) per settings group, the `enabled` toggle first."""
        groups: dict[str, list[Widget]] = {}
        for info in self.app.settings.describe():
            group, _, name = info.key.partition(".")
            if group in HIDDEN_GROUPS:
                continue
            if info.type == "bool":
                kind = "toggle"
            elif info.choices:
                kind = "choice"
            elif info.type in ("float", "int") and info.range is not None:
                kind = info.type
            else:
                kind = "text"
            w = Widget(info.key, kind, name, info.value, info.range, info.choices, info.help)
            groups.setdefault(group, []).append(w)
        return [(g, sorted(ws, key=lambda w: (w.label != "enabled", w.label)))
                for g, ws in sorted(groups.items())]

    def widget(self, key: str) -> Widget:
        """The widget of setting `key`."""
        for _, widgets in self.sections():
            for w in widgets:
                if w.key == key:
                    return w
        raise KeyError(key)

    def set(self, key: str, value: Any) -> Any:
        """Change a setting as a widget does (validated; a feature switch recompiles)."""
        return self.app.settings.set(key, value)

    def try_set(self, key: str, value: Any) -> bool:
        """Change a setting from a widget: a value the settings refuse (a slider pushing
        min_ev past max_ev) leaves it as it was and becomes the menu's warning line."""
        try:
            self.set(key, value)
        except SettingsError as exc:
            self.warning = str(exc)
            return False
        self.warning = None
        return True

    def resources(self) -> list[str]:
        """Textures of the compiled graph the buffer view can show."""
        compiled = self.app.compiled
        if compiled is None:
            return []
        return viewable(compiled)

    def show(self, names: list[str]) -> None:
        """Show these resources in the split screen (none: the normal image)."""
        show_buffers(self.app, self.view, names)

    def toggle_buffer(self, name: str) -> None:
        """Add or remove one resource from the split screen."""
        names = [n for n in self.view.resources if n != name]
        if name not in self.view.resources:
            names.append(name)
        self.show(names)

    def set_time_of_day(self, value: float) -> None:
        """Move the sun to `value` (0..1, 0.5 noon) at the next tick."""
        self.scene.set_time_of_day = float(value) % 1.0

    def set_camera_speed(self, value: float) -> None:
        """Set the camera's speed (m/s) at the next tick."""
        self.scene.set_camera_speed = max(0.0, float(value))


class MenuSystem(System):
    """Applies the menu's scene controls, mirrors the values, toggles menu/HUD on F1/F2."""

    name = "menu"
    phase = Phase.SIM
    reads = (InputState,)
    writes = (Sun, Camera)
    after = ("input",)
    before = ("camera",)  # and so before the sun, streaming and the clipmap

    def __init__(self, scene: SceneControls) -> None:
        self.scene = scene

    def run(self, app: App, dt: float) -> None:
        """Apply waiting changes and key toggles."""
        for _, state in esper.get_component(InputState):
            for ev in state.events:
                if ev[0] == "key" and ev[2] == "press" and ev[1] in ("F1", "F2"):
                    key = "menu.enabled" if ev[1] == "F1" else "hud.enabled"
                    app.settings.set(key, not app.settings.value(key))
        for _, sun in esper.get_component(Sun):
            if self.scene.set_time_of_day is not None:
                sun.time_of_day = self.scene.set_time_of_day
            self.scene.time_of_day = sun.time_of_day
        for _, cam in esper.get_component(Camera):
            if self.scene.set_camera_speed is not None:
                cam.speed = self.scene.set_camera_speed
            self.scene.camera_speed = cam.speed
        self.scene.set_time_of_day = self.scene.set_camera_speed = None


class _Overlay:
    """An ImGui context of its own and the renderer drawing it into the pass's target."""

    def __init__(self) -> None:
        self.context: Any = None
        self.renderer: Any = None
        self.frames = 0
        self.last = time.perf_counter()

    def prepare(self, gl: moderngl.Context) -> None:
        # Dear ImGui (0.4 s to import) loads only when the menu or HUD is first drawn
        from imgui_bundle import imgui

        from engine.gpu.imgui_renderer import ImGuiRenderer

        if self.context is None:
            self.context = imgui.create_context()
            imgui.set_current_context(self.context)
            imgui.get_io().set_ini_filename("")  # no imgui.ini written
            imgui.style_colors_dark()
        imgui.set_current_context(self.context)
        if self.renderer is None:
            self.renderer = ImGuiRenderer(gl)

    def release(self) -> None:
        from imgui_bundle import imgui  # loaded by prepare(); see there

        if self.renderer is not None:
            self.renderer.release()
            self.renderer = None
        if self.context is not None:
            imgui.destroy_context(self.context)
            self.context = None

    def draw(self, ctx: PassContext, ui: UiInput, build: Any) -> None:
        """One ImGui frame of `build()`; the very first frame of a context is laid out
        twice, as ImGui sizes auto-fitting windows on their first frame and shows them on
        the second."""
        from imgui_bundle import imgui  # loaded by prepare(); see there

        imgui.set_current_context(self.context)
        io = imgui.get_io()
        io.display_size = (float(ctx.size[0]), float(ctx.size[1]))
        now = time.perf_counter()
        io.delta_time = max(1e-4, min(now - self.last, 1.0)) if self.frames else 1 / 60
        self.last = now
        io.add_mouse_pos_event(*ui.pos)
        for i, down in enumerate(ui.down):
            io.add_mouse_button_event(i, down)
        if ui.wheel:
            io.add_mouse_wheel_event(0.0, ui.wheel)
            ui.wheel = 0.0
        for _ in range(2 if self.frames == 0 else 1):
            imgui.new_frame()
            build(imgui)
            imgui.render()
        self.frames += 1
        self.renderer.render(imgui.get_draw_data(), ctx.fbo, ctx.size)


def reload_errors(app: App) -> list[str]:
    """The errors of files that failed to reload (`file:line: ...`), one line each."""
    watch = app.hot_reload
    if watch is None:
        return []
    return [f"{what}: {' | '.join(ln.strip() for ln in error.splitlines() if ln.strip())}"
            for what, error in sorted(watch.errors.items())]


def _error_lines(app: App, imgui: Any) -> None:
    for line in reload_errors(app):
        imgui.text_colored((1.0, 0.35, 0.3, 1.0), line)


def _build_menu(model: MenuModel, imgui: Any, size: tuple[int, int]) -> None:
    """The menu window: a settings tab and a buffer-view tab."""
    first = imgui.Cond_.first_use_ever
    imgui.set_next_window_pos((8, 8), first)
    imgui.set_next_window_size((min(340.0, max(200.0, 0.45 * size[0])), size[1] - 16), first)
    imgui.begin("Graphics (F1)")
    _error_lines(model.app, imgui)
    if model.warning:
        imgui.text_colored((1.0, 0.75, 0.3, 1.0), model.warning)
    imgui.push_item_width(-100.0)  # leave room for the labels
    if imgui.begin_tab_bar("tabs"):
        if imgui.begin_tab_item("Settings")[0]:
            scene = model.scene
            changed, v = imgui.slider_float("time of day", scene.time_of_day, 0.0, 1.0)
            if changed:
                model.set_time_of_day(v)
            changed, v = imgui.slider_float("camera speed", scene.camera_speed, 1.0, 400.0)
            if changed:
                model.set_camera_speed(v)
            for group, widgets in model.sections():
                if not imgui.collapsing_header(group, imgui.TreeNodeFlags_.default_open):
                    continue
                for w in widgets:
                    _widget(model, imgui, w)
            imgui.end_tab_item()
        if imgui.begin_tab_item("Buffers")[0]:
            imgui.text("split screen: pick any graph resource")
            for name in model.resources():
                changed, _ = imgui.checkbox(name, name in model.view.resources)
                if changed:
                    model.toggle_buffer(name)
            imgui.end_tab_item()
        imgui.end_tab_bar()
    imgui.pop_item_width()
    imgui.end()


def _widget(model: MenuModel, imgui: Any, w: Widget) -> None:
    """One setting's control."""
    label = f"{w.label}##{w.key}"
    changed, value = False, w.value
    if w.kind == "toggle":
        changed, value = imgui.checkbox(label, bool(w.value))
    elif w.kind == "choice" and w.choices:
        changed, index = imgui.combo(label, list(w.choices).index(w.value), list(w.choices))
        value = w.choices[index]
    elif w.kind == "float" and w.range:
        changed, value = imgui.slider_float(label, float(w.value), *map(float, w.range))
    elif w.kind == "int" and w.range:
        changed, value = imgui.slider_int(label, int(w.value), *map(int, w.range))
    else:
        imgui.text(f"{w.label}: {w.value}")
    if imgui.is_item_hovered() and w.help:
        imgui.set_tooltip(w.help)
    if changed:
        model.try_set(w.key, value)


def rate_line(stats: FrameStats) -> str:
    """The HUD's first line: fps and frame time, or dashes until a frame time was measured
    (a one-frame render has none; 0.0 fps would be wrong)."""
    if not stats.times:
        return "     - fps        - ms"
    return f"{stats.fps:6.1f} fps  {stats.frame_ms:7.2f} ms"


def submitted_lines(counts: DrawCounts | None) -> list[str]:
    """The HUD's lines on what a frame submitted (none before a frame was counted)."""
    if counts is None:
        return []
    return [f"{counts.draws} draws  {counts.triangles / 1e3:.1f}k tris  "
            f"{counts.state_changes} states",
            f"{counts.program_binds} programs  {counts.texture_binds} textures  "
            f"{counts.instances} instances"]


def _build_hud(app: App, stats: FrameStats, imgui: Any, size: tuple[int, int]) -> None:
    """fps, frame time, what the last frame submitted, and its pass times (profiler)."""
    imgui.set_next_window_pos((size[0] - 8, 8), imgui.Cond_.always, (1.0, 0.0))
    imgui.set_next_window_bg_alpha(0.6)
    flags = (imgui.WindowFlags_.no_decoration | imgui.WindowFlags_.always_auto_resize
             | imgui.WindowFlags_.no_inputs)
    imgui.begin("hud", None, flags)
    imgui.text(rate_line(stats))
    _error_lines(app, imgui)
    passes = app.profiler.last_frame("gpu") or app.profiler.last_frame("pass")
    if not app.profiler.enabled:
        imgui.text("per-pass times: profiler off")
    for line in submitted_lines(app.profiler.last_frame_counts()):
        imgui.text(line)
    for name, ms in sorted(passes.items(), key=lambda kv: -kv[1])[:16]:
        imgui.text(f"{name:22} {ms:7.2f} ms")
    imgui.end()


def _label_tiles(view: BufferView, imgui: Any, size: tuple[int, int]) -> None:
    """The name of every buffer-view tile in its top-left corner."""
    draw = imgui.get_foreground_draw_list()
    for name, (x, y, _w, h) in zip(view.resources, view_tiles(len(view.resources), size),
                                  strict=False):
        top = size[1] - (y + h)
        draw.add_rect_filled((x + 2, top + 2), (x + 8 + 7 * len(name), top + 18),
                             imgui.get_color_u32((0.0, 0.0, 0.0, 0.6)))
        draw.add_text((x + 5, top + 3), imgui.get_color_u32((1.0, 1.0, 0.6, 1.0)), name)


def menu(app: App) -> None:
    """Feature: the menu model, its system, and the `ui.menu` and `ui.hud` passes."""
    app.settings.add(MenuSettings)
    app.settings.add(HudSettings)
    view = app.resources.get(BufferView)
    if view is None:
        view = app.resources[BufferView] = BufferView()
    scene = SceneControls()
    model = MenuModel(app, view, scene)
    stats = FrameStats()
    ui = UiInput()
    app.resources[MenuModel] = model
    app.resources[FrameStats] = stats
    app.resources[UiInput] = ui
    app.add_system(MenuSystem(scene))
    overlays = {"menu": _Overlay(), "hud": _Overlay()}
    for o in overlays.values():
        app.on_close(o.release)

    def draw_menu(ctx: PassContext) -> None:
        def build(imgui: Any) -> None:
            _build_menu(model, imgui, ctx.size)
            _label_tiles(view, imgui, ctx.size)
        overlays["menu"].draw(ctx, ui, build)

    def draw_hud(ctx: PassContext) -> None:
        stats.tick(time.perf_counter())
        overlays["hud"].draw(ctx, UiInput(), lambda imgui: _build_hud(app, stats, imgui, ctx.size))

    state = PassState(blend="alpha")
    app.graph.add_pass("ui.menu", draw_menu, stage=Stage.UI, slot=UiSlot.WINDOWS,
                       feature="menu", state=state, writes=(Write(LDR.name),),
                       prepare=overlays["menu"].prepare)
    app.graph.add_pass("ui.hud", draw_hud, stage=Stage.UI, slot=UiSlot.HUD, feature="hud",
                       state=state, writes=(Write(LDR.name),), prepare=overlays["hud"].prepare)

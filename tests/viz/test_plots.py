"""Figures say what they show: titles, legends, ticks, shared scales; the GIF streams frames."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure
from PIL import Image

import sins.viz.plots as splots
from sins.analysis import plots as aplots
from sins.analysis.data import describe_study
from sins.analysis.options import AnalysisOptions
from sins.analysis.pipeline import run_analysis
from sins.analysis.synthetic import make_study1
from sins.sim.world import World, load_world
from sins.viz import animation
from sins.viz.animation import TraceRecorder, render_gif

WORLD = Path(__file__).resolve().parents[2] / "worlds" / "clutter15.yaml"


@pytest.fixture
def world() -> World:
    return load_world(WORLD)


@pytest.fixture
def captured(monkeypatch: pytest.MonkeyPatch) -> list[Figure]:
    figures: list[Figure] = []

    def keep(fig: Figure, path: Path, *args: Any, **kwargs: Any) -> Path:
        figures.append(fig)
        return path

    monkeypatch.setattr(splots, "save_figure", keep)
    monkeypatch.setattr(aplots, "_save", keep)
    return figures


def test_static_paths_are_not_a_learning_curve(world: World, captured: list[Figure],
                                               tmp_path: Path) -> None:
    paths = [np.array([[3.0, 3.0], [4.0, 4.0]])] * 5
    splots.plot_paths(world, paths, [f"trial {i}" for i in range(1, 6)], tmp_path / "p.png",
                      times=[120.0, 100.0, 300.0, 110.0, 160.0], title="w: static, 5 trials")
    right = captured[0].axes[1]
    assert right.get_title() == "time per trial"
    assert right.get_legend() is None  # no "running median of 5" over 5 points
    ticks = [t for t in right.get_xticks() if 1 <= t <= 5]
    assert ticks and all(float(t).is_integer() for t in ticks)


def test_world_show_has_a_legend_for_start_and_goal(world: World, captured: list[Figure],
                                                    tmp_path: Path) -> None:
    splots.plot_world(world, tmp_path / "w.png")
    legend = captured[0].axes[0].get_legend()
    assert {"start", "goal"} <= {t.get_text() for t in legend.get_texts()}


def test_world_show_names_walls_and_only_what_the_world_holds(captured: list[Figure],
                                                              tmp_path: Path) -> None:
    canyon = load_world(WORLD.with_name("box-canyon.yaml"))
    splots.plot_world(canyon, tmp_path / "w.png")
    ax = captured[0].axes[0]
    names = {t.get_text() for t in ax.get_legend().get_texts()}
    assert "wall" in names and "obstacle" not in names
    assert "1 wall of 3 segments" in ax.get_title()


def test_case_plot_says_normalised_and_which_colour_is_which(captured: list[Figure],
                                                             tmp_path: Path) -> None:
    case = np.linspace(0, 1, 24).reshape(3, 8)
    splots.plot_case(case, list("abcd"), list("efgh"), tmp_path / "c.png", "case 0")
    fig = captured[0]
    texts = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert any(t.startswith("input") for t in texts) and any(t.startswith("output") for t in texts)
    assert "normalised" in fig.get_supylabel()


def test_the_gif_reports_progress_and_keeps_every_frame(world: World, tmp_path: Path) -> None:
    trace = TraceRecorder()
    for k in range(30):
        trace.poses.append(np.array([3.0 + k * 0.3, 3.0 + k * 0.3]))
        trace.ranges.append(np.full(16, 2.0))
        trace.bearings.append(np.linspace(0, 2 * np.pi, 16, endpoint=False))
        trace.vectors.append(np.full((5, 2), 50.0))  # would leave the arena unclipped
        trace.params.append(np.array([0.5, 1.0, 0.5, 10.0]))
        trace.times.append(k * 0.1)
    calls: list[tuple[int, int]] = []
    out = tmp_path / "t.gif"
    render_gif(world, trace, out, 0.3, max_frames=12,
               progress=lambda done, total: calls.append((done, total)))
    assert calls == [(i, 12) for i in range(1, 13)]
    with Image.open(out) as gif:
        assert gif.n_frames == 12


@pytest.mark.parametrize(("width", "height"), [(30.0, 30.0), (4.3, 7.6), (20.0, 8.0)])
def test_the_gif_frame_is_the_arena_plus_its_labels(width: float, height: float,
                                                     tmp_path: Path) -> None:
    """No empty bands: the arena takes most of each frame whatever its shape, and the
    frame is the size the layout promises."""
    world = World(width=width, height=height, start=np.array([1.0, 1.0]),
                  goal=np.array([width - 1.0, height - 1.0]), circles=np.zeros((0, 3)))
    layout = animation._layout(world)
    _, _, w, h = layout.axes_rect()
    assert w * h > 0.55
    trace = TraceRecorder()
    for k in range(3):
        trace.poses.append(np.array([1.0 + k * 0.1, 1.0]))
        trace.ranges.append(np.full(16, 1.0))
        trace.bearings.append(np.linspace(0, 2 * np.pi, 16, endpoint=False))
        trace.vectors.append(np.zeros((5, 2)))
        trace.params.append(np.array([0.5, 1.0, 0.5, 10.0]))
        trace.times.append(k * 0.1)
    out = tmp_path / "t.gif"
    render_gif(world, trace, out, 0.2, max_frames=3)
    fw, fh = layout.size
    with Image.open(out) as gif:
        size = gif.size
    assert abs(size[0] - fw * animation.DPI) <= 1 and abs(size[1] - fh * animation.DPI) <= 1


@pytest.fixture(scope="module")
def outcome() -> Any:
    frame = make_study1(2, experiences=6, learners=2)
    study = describe_study(frame, Path("trials.csv"))
    return run_analysis(study, AnalysisOptions(mixed_model=False))


def test_contour_panels_share_one_scale_and_show_the_design(outcome: Any, captured: list[Figure],
                                                            tmp_path: Path) -> None:
    aplots.contour(outcome.contour_points, outcome.std, tmp_path / "c.png", outcome.medians)
    fig = captured[0]
    panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(panels) == 3
    fills = [c for ax in panels for c in ax.collections if hasattr(c, "levels")
             and getattr(c, "filled", False)]
    assert len({tuple(np.round(f.levels, 9)) for f in fills}) == 1
    assert len({(f.norm.vmin, f.norm.vmax) for f in fills}) == 1
    assert sum(1 for ax in fig.axes if ax.get_label() == "<colorbar>") == 1
    for ax in panels:
        assert ax.get_legend() is None  # the legend is the figure's, below the panels
        assert ax.texts  # contour labels
        x0, x1 = ax.get_xlim()
        assert x0 < 10 and x1 > 80  # the frame does not cut markers at the region's edge
    assert fig.legends and "design points" in [t.get_text() for t in fig.legends[0].get_texts()]


def test_a_constant_case_count_starts_at_zero(captured: list[Figure], tmp_path: Path) -> None:
    table = pd.DataFrame({
        "panel": "cell", "cell": 0, "group": "cell 0", "experience": [1, 2, 3], "n": 5,
        "n_cases_median": 10.0, "n_cases_q1": 10.0, "n_cases_q3": 10.0,
        "mean_case_length_median": [2.0, 3.0, 4.0], "mean_case_length_q1": [2.0, 3.0, 4.0],
        "mean_case_length_q3": [2.0, 3.0, 4.0],
    })
    aplots.case_profile(table, {"cell": "cell 0"}, tmp_path / "p.png")
    low, high = captured[0].axes[0].get_ylim()
    assert low == 0.0 and high >= 10.0


def test_the_learning_curve_says_what_its_medians_are_over(outcome: Any, captured: list[Figure],
                                                           tmp_path: Path) -> None:
    aplots.learning_curve(outcome.tables["learning_curve"], outcome.labels, tmp_path / "l.png")
    everything, cell = captured[0].axes
    names = [t.get_text() for t in everything.get_legend().get_texts()]
    assert any("of 16 configurations' medians" in n and "interquartile" in n for n in names)
    names = [t.get_text() for t in cell.get_legend().get_texts()]
    assert any("of 2 learners" in n for n in names)
    assert "fitted (this cell only)" in names  # beside the full model's curve for that cell

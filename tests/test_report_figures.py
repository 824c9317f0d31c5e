"""Run figures readable at a glance (issue 13): state bands with one legend, no glyph warnings."""

from __future__ import annotations

import warnings

import numpy as np

from sprayavoid.report.figures import drawable, mark_states, save, sensor_time_series, state_runs


def _ticks(n=200):
    t = np.arange(n) * 0.1
    states = np.array(["q0"] * n, dtype=object)
    for k in range(0, n - 20, 40):  # many avoidances: stretches of q1, q3, q6
        states[k + 5 : k + 10], states[k + 10 : k + 14], states[k + 14 : k + 20] = "q1", "q3", "q6"
    cols = {"t": t, "state": states.astype(str)}
    for name in ("d_c_m", "d_b_m", "d1_m", "d2_m", "d3_m", "d4_m", "cmd_forward_mps", "cmd_lateral_mps", "vx", "vy"):
        cols[name] = np.sin(t)
    return cols


def test_state_runs_are_the_stretches_of_each_avoidance_state():
    ticks = _ticks()
    runs = state_runs(ticks["t"], ticks["state"])
    assert [r[0] for r in runs[:3]] == ["q1", "q3", "q6"] and len(runs) == 15
    assert all(b > a for _, a, b in runs)


def test_the_time_series_shades_states_with_one_legend_and_no_labels(tmp_path):
    fig = sensor_time_series(_ticks(), title="field")
    assert len(fig.legends) == 1 and [t.get_text() for t in fig.legends[0].get_texts()] == ["q1", "q3", "q6"]
    assert not any(t.get_text().startswith("q") for ax in fig.axes for t in ax.texts)  # no clumped labels
    assert all(len(ax.patches) >= 15 for ax in fig.axes)  # the bands
    save(fig, tmp_path / "ts.png")
    assert (tmp_path / "ts.png").stat().st_size > 1000


def test_a_name_the_font_cannot_draw_gives_no_boxes_and_no_warnings(tmp_path):
    import matplotlib.pyplot as plt

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a missing glyph is a warning from matplotlib
        fig = sensor_time_series(_ticks(40), title="田んぼ 1: sensors")
        save(fig, tmp_path / "cjk.png")
    assert drawable("plain field 1") == "plain field 1"
    fig, ax = plt.subplots()
    assert mark_states(ax, np.arange(3.0), np.array(["q0", "q0", "q0"])) == set()
    plt.close(fig)

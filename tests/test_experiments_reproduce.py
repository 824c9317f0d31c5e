"""``sprayavoid reproduce``: the full reproduction runs once per session into a temporary folder;
its outputs are checked for structure, and the JSON against the acceptance bands of issue 7.

Bands that our model does not meet are kept visible as strict xfails, one per failing case, with
the measured numbers and the reason (the model is not bent to the paper; see docs/reproduction.md).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from sprayavoid.cli.main import cli
from sprayavoid.experiments import paper, reproduce, runner, segment1, segment2, segment3, segment4
from sprayavoid.experiments.runner import load_record

PNG = b"\x89PNG\r\n\x1a\n"

# --- the cases our model misses (measured; see docs/reproduction.md) -------------------------
FAST = (
    "our vehicle accelerates and brakes at its θ_max-limited rate on every leg; the paper's takes far longer at high "
    "load (its times grow 1.7× from 10 % to 100 %), so our missions are shorter"
)
S1_TIME_XFAIL: dict[float, str] = {}  # every Segment 1 travel time is within ±25 % of the paper's
S3_TIME_XFAIL = {
    (4.0, 0.75): f"ours 125.2 s vs paper 198.1 s (−37 %): {FAST}",
    (3.0, 0.75): f"ours 152.9 s vs paper 254.6 s (−40 %): {FAST}",
}
HOLES = (
    "at the 2 m gap both lines next to obstacles 1 and 3/4 sidestep (the obstacles are 1 m from two lines), each "
    "leaving a d_s-sized hole the neighbouring line cannot fill"
)
S3_COVERAGE_XFAIL = {
    (2.0, 0.10): f"ours 96.21 % vs paper 98.05 % (band ≥ 97 %): {HOLES}",
    (2.0, 0.25): f"ours 96.16 % vs paper 98.08 %: {HOLES}",
    (2.0, 0.50): f"ours 96.41 % vs paper 98.02 %: {HOLES}",
    # was 97.29 % before the yaw-rate anti-windup; its leg-5 first pass now sidesteps 0.47 m
    # instead of 0.03 m (a side/clear decision sensitive to the exact radar hits)
    (2.0, 0.75): f"ours 96.73 % vs paper 98.13 %: {HOLES}",
}
S3_MEAN_COVERAGE_XFAIL = {
    2.0: f"ours 96.63 % vs paper 98.15 % (band ≥ 98 %): {HOLES}",
}
S3_INCREASE_XFAIL = {
    4.0: "ours 7.85 m vs paper 2.58 m (band 1.29–5.16 m): our sidesteps are full rectangles (≈ 1.2–1.4 m out and back) on "
    "3–4 passes; the paper's increase is smaller than one such detour per obstacle",
    2.0: "ours 13.63 m vs paper 4.97 m (band 2.48–9.93 m): 8 avoidances per mission (two lines per obstacle), each "
    "≈ 1–2 m of extra path",
}
S4_COVERAGE_XFAIL = {
    0.10: "ours 90.98 % vs paper 95.41 % (band ≥ 93 %): with d_s = 2 m each sidestep moves ≥ 2 m off a 3 m-spaced line; "
    "the lines exactly d_s from the 2 × 2 m pillar (y = 0 and y = −6) avoid it too, and the y = −6 detour runs into "
    "obstacle 4's corridor and avoids again, so the holes are larger than the paper's",
    0.50: "ours 92.30 % vs paper 94.87 % (band ≥ 93 %): as at 10 %",
    1.00: "ours 92.73 % vs paper 95.35 % (band ≥ 93 %): as at 10 %",
}
S2_SHORTER_XFAIL = {
    ("box", -0.10): "line y = +0.10: shorter side left (0.395 vs 0.595 m) but the lasers' d3 ≥ d1 rule (docs/method.md §6.3 q2) "
    "picks right: both front lasers hit the tilted box and S3 reaches further along its long face",
    ("box", -0.05): "line y = +0.05: shorter side left (0.445 vs 0.545 m), d3 ≥ d1 picks right (as at +0.10)",
}


def _cases(keys, xfails, ids=None):
    out = []
    for i, k in enumerate(keys):
        marks = [pytest.mark.xfail(strict=True, reason=xfails[k])] if k in xfails else []
        out.append(pytest.param(k, marks=marks, id=None if ids is None else ids[i]))
    return out


# --- the reproduction (once per session) -----------------------------------------------------
@pytest.fixture(scope="session")
def repro(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("reproduce")
    reproduce(out_dir=out, workers=2)
    return out


def doc(out: Path, n: int) -> dict:
    return json.loads((out / f"segment{n}.json").read_text())


def s1_row(out: Path, level: float) -> dict:
    return next(r for r in doc(out, 1)["rows"] if r["params"]["liquid_level"] == level)


def s3_row(out: Path, gap: float, level: float) -> dict:
    return next(r for r in doc(out, 3)["rows"] if (r["params"]["path_gap_m"], r["params"]["liquid_level"]) == (gap, level))


# --- outputs -----------------------------------------------------------------------------------
def test_every_segment_writes_json_md_and_figures(repro):
    for n, rows in ((1, 6), (2, 105), (3, 15), (4, 3)):
        d = doc(repro, n)
        assert d["segment"] == n and len(d["rows"]) == rows
        assert (repro / f"segment{n}.md").read_text().startswith(f"## Segment {n}")
        assert d["checks"] and all(set(c) == {"name", "case", "value", "band", "passed"} for c in d["checks"])
    rep = json.loads((repro / "reproduce.json").read_text())
    assert rep["timing"]["runs"] == 147 and rep["timing"]["sim_seconds"] > 4000
    assert set(rep["timing"]["per_segment"]) == {"1", "2", "3", "4"}
    names = {
        "segment1_paths",
        "segment1_timeseries",
        "segment1_levels",
        "segment1_times",
        "segment2_approaches",
        "segment2_sweep",
        "segment3_paths",
        "segment3_coverage",
        "segment4_coverage",
    }
    assert set(rep["figures"]) == names
    for name in names:
        p = repro / "figures" / f"{name}.png"
        assert p.read_bytes()[:8] == PNG and p.stat().st_size > 10_000
    readme = (repro / "README.md").read_text()
    assert all(f"## Segment {n}" in readme for n in (1, 2, 3, 4))
    assert not list(repro.rglob("*.tmp"))  # atomic writes leave no temporary files


def test_spray_missions_have_patch_on_columns(repro):
    """Segments 3 and 4: each paper mission has a patch twin (patch route, real sprayer) whose
    figures sit beside it; the patch never lowers the sprayable coverage, flies without a collision
    and is in the tables."""
    for n in (3, 4):
        for r in doc(repro, n)["rows"]:
            p = r["patch"]
            assert p is not None and p["collisions"] == 0, r["run_id"]
            assert p["patch_passes"] >= 1 and p["patch_time_s"] > 0.0
            assert p["sprayable_coverage_pct"] >= p["sprayable_coverage_before_patch_pct"]
            assert p["patch_time_pct"] == pytest.approx(100.0 * p["patch_time_s"] / p["lines_time_s"])
        text = (repro / f"segment{n}.md").read_text()
        assert "Patch on" in text and "sprayable %, with patch" in text
    # the paper's rows keep the paper's assumption (legs rule, no patch): their twins differ
    r = s3_row(repro, 3.0, 0.10)
    assert r["patch"]["coverage_pct"] != r["ours"]["coverage_pct"]


def test_rows_carry_parameters_ours_paper_and_difference(repro):
    for n in (1, 3, 4):
        for r in doc(repro, n)["rows"]:
            assert {"run_id", "params", "ours", "paper", "diff", "diff_pct"} <= set(r)
            assert "liquid_level" in r["params"] and "safe_distance_m" in r["params"]
            for k, d in r["diff"].items():
                if isinstance(d, float):
                    assert d == pytest.approx(r["ours"][k] - r["paper"][k])
                    assert r["diff_pct"][k] == pytest.approx(100 * d / r["paper"][k])
    r = s3_row(repro, 2.0, 1.00)
    assert r["paper"]["mission_time_s"] == 389.5 and r["paper"]["coverage_pct"] == 98.47
    assert r["params"] == {"path_gap_m": 2.0, "speed_mps": 2.5, "liquid_level": 1.0, "safe_distance_m": 1.0}
    assert r["ours"]["ideal_length_m"] == pytest.approx(295.0) and r["ours"]["ideal_area_m2"] == pytest.approx(588.0)
    s4 = doc(repro, 4)["rows"]
    assert [r["paper"]["coverage_pct"] for r in s4] == [95.41, 94.87, 95.35]
    assert all(r["params"]["safe_distance_m"] == 2.0 for r in s4)


def test_segment1_timeline_is_compared_with_fig10(repro):
    r = s1_row(repro, 0.10)
    tl, ptl = r["ours"]["timeline_s"], r["paper"]["timeline_s"]
    assert ptl == paper.FIG10_TIMELINE_S
    assert tl["forward"] == pytest.approx(5.0, abs=0.05)  # the main flight starts after the 5 s hold, like the paper's
    order = ["forward", "slow_down", "sidestep", "pass", "return", "on_line", "total"]
    assert [tl[k] for k in order] == sorted(tl[k] for k in order)
    assert r["diff"]["timeline_s"]["slow_down"] == pytest.approx(tl["slow_down"] - 9.4)
    md = (repro / "segment1.md").read_text()
    assert "25.8" in md and "Timeline at 10 %" in md


def test_markdown_shows_ours_beside_the_paper(repro):
    md3 = (repro / "segment3.md").read_text()
    r = s3_row(repro, 4.0, 0.10)
    assert f"{r['ours']['mission_time_s']:.1f} / 121.9" in md3
    assert f"{r['ours']['coverage_pct']:.2f} / 98.64" in md3
    md4 = (repro / "segment4.md").read_text()
    assert "/ 95.41" in md4 and "/ 94.87" in md4
    md2 = (repro / "segment2.md").read_text()
    assert "| left |" in md2 and "Every sweep run" in md2


def test_saved_tables_hold_what_the_figures_need(repro):
    rec = json.loads((repro / "runs" / "segment1" / "level_010" / "record.json").read_text())
    assert rec["files"] == {"trajectory": "trajectory.parquet", "ticks": "ticks.parquet"}
    from sprayavoid.io.tables import read_table

    tr = read_table(repro / "runs" / "segment1" / "level_010" / "trajectory.parquet")
    assert set(runner.TRAJECTORY_COLUMNS) <= set(tr)
    dt = float((tr["t"][-2] - tr["t"][1]) / (len(tr["t"]) - 3))
    assert dt == pytest.approx(1 / runner.TRAJECTORY_RATE_HZ, rel=0.01)
    assert tr["t"][-1] == pytest.approx(rec["metrics"]["sim_time_s"], abs=0.01)
    ticks = read_table(repro / "runs" / "segment1" / "level_010" / "ticks.parquet")
    assert {"state", "d_b_m", "d_c_m", "d1_m", "d4_m", "cmd_forward_mps", "cmd_lateral_mps"} <= set(ticks)
    cov = json.loads((repro / "runs" / "segment3" / "gap2_level_010" / "coverage.json").read_text())
    assert cov["coverage_pct"] == pytest.approx(s3_row(repro, 2.0, 0.10)["ours"]["coverage_pct"], abs=1e-9)
    assert cov["uncovered"].startswith(("POLYGON", "MULTIPOLYGON"))


def test_figures_are_drawn_from_saved_results_only(repro, tmp_path, monkeypatch):
    import shutil

    import sprayavoid.app.run
    import sprayavoid.sim.loop
    from sprayavoid.report.paper_figures import segment_figures

    def no_sim(*a, **k):
        raise AssertionError("a figure function simulated")

    monkeypatch.setattr(sprayavoid.app.run, "run_scenario", no_sim)
    monkeypatch.setattr(sprayavoid.sim.loop, "simulate", no_sim)
    monkeypatch.setattr(runner, "run_scenario", no_sim)
    copy = tmp_path / "copy"
    shutil.copytree(repro, copy, ignore=shutil.ignore_patterns("figures"))
    paths = segment_figures(1, copy) | segment_figures(4, copy)
    assert all(p.read_bytes()[:8] == PNG for p in paths.values())


def test_resume_reuses_complete_runs_and_redoes_changed_ones(repro, tmp_path, monkeypatch):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(repro / "runs" / "segment1", copy / "runs" / "segment1")
    # corrupt one run's key: it no longer matches its spec, so it is run again
    p = copy / "runs" / "segment1" / "level_050" / "record.json"
    rec = json.loads(p.read_text())
    rec["key"] = "stale"
    p.write_text(json.dumps(rec))
    ran = []
    real = runner.execute

    def counting(spec, out_dir):
        ran.append(spec.run_id)
        return real(spec, out_dir)

    monkeypatch.setattr(runner, "execute", counting)
    result = reproduce(segments=[1], out_dir=copy, workers=1, resume=True, figures=False)
    assert ran == ["level_050"]
    ours = {r["run_id"]: r["ours"]["mission_time_s"] for r in result["documents"][1]["rows"]}
    assert ours == {r["run_id"]: r["ours"]["mission_time_s"] for r in doc(repro, 1)["rows"]}
    spec = segment1.specs()[0]
    assert load_record(spec, copy) is not None
    (copy / "runs" / "segment1" / spec.run_id / "trajectory.parquet").unlink()
    assert load_record(spec, copy) is None  # a run missing a file is incomplete


def test_cli_reproduce_one_segment(tmp_path):
    res = CliRunner().invoke(cli, ["reproduce", "--segment", "4", "--out", str(tmp_path), "--workers", "1", "--no-figures"])
    assert res.exit_code == 0, res.output
    assert "## Segment 4" in res.output and "95.41" in res.output and "acceptance bands:" in res.output
    assert (tmp_path / "segment4.json").is_file() and not (tmp_path / "segment1.json").exists()
    assert not (tmp_path / "figures").exists()


def test_cli_reproduce_rejects_an_unknown_segment(tmp_path):
    res = CliRunner().invoke(cli, ["reproduce", "--segment", "5", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "5" in res.output
    assert "reproduce" in CliRunner().invoke(cli, ["--help"]).output


# --- Segment 1 bands ---------------------------------------------------------------------------
LEVELS1 = list(paper.SEGMENT1_LEVELS)


@pytest.mark.parametrize("level", LEVELS1)
def test_segment1_completes_without_collision_avoiding_right(repro, level):
    o = s1_row(repro, level)["ours"]
    assert o["status"] == "completed" and o["collisions"] == 0
    assert o["avoidances"] == 1 and o["avoidance_sides"] == ["right"]


@pytest.mark.parametrize("level", LEVELS1)
def test_segment1_state_sequence(repro, level):
    assert s1_row(repro, level)["ours"]["state_sequence"] == ["q0", "q1", "q2", "q3", "q5", "q6", "q8", "q9", "q0"]


@pytest.mark.parametrize("level", LEVELS1)
def test_segment1_y_max_move_110_to_145_cm(repro, level):
    assert 110.0 <= s1_row(repro, level)["ours"]["y_max_move_cm"] <= 145.0


@pytest.mark.parametrize("level", LEVELS1)
def test_segment1_min_clearance_at_least_0_9_ds(repro, level):
    r = s1_row(repro, level)
    assert r["ours"]["min_clearance_m"] >= 0.9 * r["params"]["safe_distance_m"]


@pytest.mark.parametrize("level", _cases(LEVELS1, S1_TIME_XFAIL))
def test_segment1_travel_time_within_25_pct(repro, level):
    r = s1_row(repro, level)
    assert r["ours"]["mission_time_s"] == pytest.approx(r["paper"]["mission_time_s"], rel=0.25)


@pytest.mark.parametrize("level", LEVELS1)
def test_segment1_z_max_fall_at_most_25_cm(repro, level):
    assert s1_row(repro, level)["ours"]["max_z_fall_cm"] <= 25.0


# --- Segment 2 bands ---------------------------------------------------------------------------
def test_segment2_left_appearing_avoided_right_and_right_appearing_left(repro):
    d = doc(repro, 2)
    side = {r["params"]["approach"]: r["ours"] for r in d["approaches"]}
    assert side["left"]["side"] == "right" and side["left"]["avoidances"] == 1
    assert side["right"]["side"] == "left" and side["right"]["avoidances"] == 1
    for o in side.values():
        assert o["status"] == "completed" and o["collisions"] == 0


SWEEP_KEYS = [
    (name, -y) for name, scn in segment2.SWEEP_SCENARIOS.items() for y in segment2.sweep_offsets(segment2._half_extent(name))
]
SWEEP_IDS = [f"{n}{lat:+.2f}" for n, lat in SWEEP_KEYS]


def sweep_row(out: Path, key) -> dict:
    name, lat = key
    return next(
        r for r in doc(out, 2)["sweep"] if r["params"]["obstacle"] == name and abs(r["params"]["obstacle_lateral_m"] - lat) < 1e-9
    )


@pytest.mark.parametrize("key", SWEEP_KEYS, ids=SWEEP_IDS)
def test_segment2_sweep_no_collision_and_clearance_at_least_0_9_ds(repro, key):
    r = sweep_row(repro, key)
    o = r["ours"]
    assert o["status"] == "completed" and o["collisions"] == 0
    assert o["avoidances"] >= 1
    assert o["min_clearance_m"] >= 0.9 * r["params"]["safe_distance_m"]


@pytest.mark.parametrize("key", _cases(SWEEP_KEYS, S2_SHORTER_XFAIL, SWEEP_IDS))
def test_segment2_sweep_takes_the_shorter_side(repro, key):
    o = sweep_row(repro, key)["ours"]
    assert o["shorter_chosen"] in (True, None)
    if o["shorter_side"] == "either":  # a line through the footprint's middle: either side is fine
        assert o["side"] in ("left", "right")


# --- Segment 3 bands ---------------------------------------------------------------------------
MISSIONS = list(paper.TABLE6)
MISSION_IDS = [f"gap{g:g}-{round(100 * lv)}" for g, lv in MISSIONS]
GAPS = list(paper.SEGMENT3_GAPS)


@pytest.mark.parametrize("key", MISSIONS, ids=MISSION_IDS)
def test_segment3_mission_completes_without_collision(repro, key):
    o = s3_row(repro, *key)["ours"]
    assert o["status"] == "completed" and o["collisions"] == 0


@pytest.mark.parametrize("key", _cases(MISSIONS, S3_COVERAGE_XFAIL, MISSION_IDS))
def test_segment3_coverage_at_least_97_pct(repro, key):
    assert s3_row(repro, *key)["ours"]["coverage_pct"] >= 97.0


@pytest.mark.parametrize("gap", _cases(GAPS, S3_MEAN_COVERAGE_XFAIL))
def test_segment3_mean_coverage_per_gap_at_least_98_pct(repro, gap):
    cov = [s3_row(repro, gap, lv)["ours"]["coverage_pct"] for lv in paper.SEGMENT3_LEVELS]
    assert sum(cov) / len(cov) >= 98.0


@pytest.mark.parametrize("key", _cases(MISSIONS, S3_TIME_XFAIL, MISSION_IDS))
def test_segment3_mission_time_within_30_pct(repro, key):
    r = s3_row(repro, *key)
    assert r["ours"]["mission_time_s"] == pytest.approx(r["paper"]["mission_time_s"], rel=0.30)


@pytest.mark.parametrize("gap", _cases(GAPS, S3_INCREASE_XFAIL))
def test_segment3_increased_length_half_to_twice_the_papers(repro, gap):
    ours = [s3_row(repro, gap, lv)["ours"]["increased_length_m"] for lv in paper.SEGMENT3_LEVELS]
    theirs = paper.table6_mean_increase_m(gap)
    assert 0.5 * theirs <= sum(ours) / len(ours) <= 2.0 * theirs


def test_segment3_aggregates_match_the_rows(repro):
    d = doc(repro, 3)
    for a in d["aggregates"]:
        cov = [s3_row(repro, a["path_gap_m"], lv)["ours"]["coverage_pct"] for lv in paper.SEGMENT3_LEVELS]
        assert a["ours"]["mean_coverage_pct"] == pytest.approx(sum(cov) / 5)
        assert a["paper"]["mean_increased_length_m"] == pytest.approx(paper.table6_mean_increase_m(a["path_gap_m"]))


# --- Segment 4 bands ---------------------------------------------------------------------------
LEVELS4 = list(paper.SEGMENT4_LEVELS)


@pytest.mark.parametrize("level", LEVELS4)
def test_segment4_completes_without_collision(repro, level):
    o = next(r for r in doc(repro, 4)["rows"] if r["params"]["liquid_level"] == level)["ours"]
    assert o["status"] == "completed" and o["collisions"] == 0


@pytest.mark.parametrize("level", _cases(LEVELS4, S4_COVERAGE_XFAIL))
def test_segment4_coverage_at_least_93_pct(repro, level):
    o = next(r for r in doc(repro, 4)["rows"] if r["params"]["liquid_level"] == level)["ours"]
    assert o["coverage_pct"] >= 93.0


def test_package_checks_agree_with_these_tests(repro):
    # the band checks written into the JSON (and the .md) say the same as the tests above
    d1 = doc(repro, 1)
    failing = {(c["name"], c["case"]) for c in d1["checks"] if not c["passed"]}
    assert failing == {("travel time", f"level {lv:.2f}") for lv in S1_TIME_XFAIL}
    d4 = doc(repro, 4)
    assert {c["case"] for c in d4["checks"] if not c["passed"]} == {
        f"gap 3 m, level {100 * lv:.0f} %" for lv in S4_COVERAGE_XFAIL
    }
    assert segment3.COVERAGE_MIN_PCT == 97.0 and segment4.COVERAGE_MIN_PCT == 93.0


# --- documents quoting the reproduction ----------------------------------------------------------
ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", ["README.md", "docs/reproduction.md"])
def test_documents_quote_this_reproduction(repro, name):
    """The README's and docs' tables are the generated ones (``reproduce --update-docs``)."""
    from sprayavoid.experiments.docs import quoted_block
    from sprayavoid.experiments.reproduce import summary_markdown

    text = (ROOT / name).read_text(encoding="utf-8")
    assert quoted_block(text), f"{name} has no reproduction markers"
    assert quoted_block(text) == summary_markdown(repro).strip(), (
        f"{name} is stale: run `sprayavoid reproduce --update-docs README.md --update-docs docs/reproduction.md`"
    )


def test_sync_docs_rewrites_only_the_marked_block(repro, tmp_path):
    from sprayavoid.errors import ConfigError
    from sprayavoid.experiments.docs import BEGIN, END, sync_docs

    doc = tmp_path / "doc.md"
    doc.write_text(f"# Title\n\n{BEGIN}\nstale table\n{END}\n\nkept\n", encoding="utf-8")
    assert sync_docs(repro, [doc]) == [doc]
    text = doc.read_text(encoding="utf-8")
    assert text.startswith("# Title\n\n") and text.endswith(f"{END}\n\nkept\n")
    assert "stale table" not in text and "### Segment 4" in text
    assert sync_docs(repro, [doc]) == []  # already current: untouched
    bad = tmp_path / "bad.md"
    bad.write_text(f"{END}\n{BEGIN}\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="bad.md"):
        sync_docs(repro, [bad])

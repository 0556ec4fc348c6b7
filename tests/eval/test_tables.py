"""Table builders on fixture metrics; bootstrap intervals on hand-checkable data."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from sgnav.eval.tables import (
    CROSS_ROOTS,
    bootstrap_interval,
    collect_table1,
    cross_markdown,
    cross_summaries,
    cross_table,
    outcome_intervals,
    table1,
    table2_markdown,
)
from sgnav.report import main


def metrics(success, collision, timeout, **kw):
    base = {
        "policy": "sg_hdrl",
        "episodes": 4,
        "first_seed": 1000,
        "success_rate": success,
        "collision_rate": collision,
        "timeout_rate": timeout,
        "time_to_goal_mean": 10.5,
        "time_to_goal_p75": 11.0,
        "time_to_goal_p90": 11.75,
        "return_mean": 2.5,
        "danger_frequency": 0.031,
        "min_dist_mean": 0.1234,
        "path_length_mean": 9.87,
    }
    return base | kw


def test_bootstrap_interval():
    assert bootstrap_interval(np.ones(50)) == (1.0, 1.0)
    lo, hi = bootstrap_interval(np.r_[np.ones(90), np.zeros(10)])
    assert lo < 0.9 < hi and hi - lo == pytest.approx(0.12, abs=0.03)  # ~ 2 * 1.96 * sqrt(.09 / 100)
    with pytest.raises(ValueError):
        bootstrap_interval(np.array([]))


def test_outcome_intervals_read_episodes_csv(tmp_path):
    path = tmp_path / "episodes.csv"
    path.write_text("seed,outcome\n1000,success\n1001,success\n1002,success\n1003,success\n")
    ci = outcome_intervals(path)
    assert ci["success"] == (1.0, 1.0) and ci["collision"] == (0.0, 0.0)


def test_table2_markdown_from_fixture_metrics():
    cols = {
        "circle 2": (metrics(1.0, 0.0, 0.0), {"success": (1.0, 1.0)}),
        "circle 8": (metrics(0.75, 0.25, 0.0, time_to_goal_p90=None), {"success": (0.5, 1.0)}),
    }
    md = table2_markdown({"sg_hdrl": cols})
    assert "## " not in md  # one method: one table, no section per method
    assert "| metric | circle 2 | circle 8 |" in md
    assert "| failures % (collision / time-out) | 0.0 [0.0, 0.0] (0.0 / 0.0) | 25.0 [0.0, 50.0] (25.0 / 0.0) |" in md
    assert "| success % | 100.0 [100.0, 100.0] | 75.0 [50.0, 100.0] |" in md
    assert "| time to goal avg / p75 / p90 (s) | 10.50 / 11.00 / 11.75 | 10.50 / 11.00 / n/a |" in md
    assert "| danger frequency % | 3.1 | 3.1 |" in md and "| avg. min distance in danger (m) | 0.123 |" in md
    assert "4 test episodes per column (scenario seeds 1000..)" in md


def test_table2_markdown_has_a_table_per_method_and_one_condition():
    col = lambda s, **kw: (metrics(s, 1 - s, 0.0, condition="paper", **kw), {"success": (s, s)})  # noqa: E731
    md = table2_markdown(
        {"sg_hdrl": {"circle 5": col(1.0), "circle 15 (r 5 m)": col(0.5)}, "lm_sarl": {"circle 5": col(0.75)}},
        {"sg_hdrl": "a.pt", "lm_sarl": "b.pt"},
    )
    sg, lm = md.index("## SG-HDRL\n"), md.index("## LM-SARL\n")
    assert sg < md.index("| metric | circle 5 | circle 15 (r 5 m) |") < lm < md.index("| metric | circle 5 |", lm)
    assert "| success % | 75.0 [75.0, 75.0] |" in md[lm:]
    assert "SG-HDRL: `a.pt`; LM-SARL: `b.pt`" in md and "the paper's diverse humans (env=paper)" in md
    with pytest.raises(ValueError, match="different conditions"):
        table2_markdown({"sg_hdrl": {"a": col(1.0), "b": (metrics(1.0, 0.0, 0.0, condition="circle"), {})}})


def write_run(folder, policy, outcomes, times, returns, **kw):
    """A fixture evaluation folder: metrics.json + episodes.csv consistent with the given episodes."""
    folder.mkdir(parents=True)
    n = len(outcomes)
    success = [t for o, t in zip(outcomes, times, strict=True) if o == "success"]
    m = (
        metrics(
            outcomes.count("success") / n,
            outcomes.count("collision") / n,
            outcomes.count("timeout") / n,
            policy=policy,
            episodes=n,
            scenario="circle_crossing",
            num_humans=5,
            time_to_goal_mean=float(np.mean(success)) if success else None,
            return_undiscounted_mean=float(np.mean(returns)),
        )
        | kw
    )
    (folder / "metrics.json").write_text(json.dumps(m))
    rows = ["seed,outcome,time,return,return_undiscounted,danger_steps,min_dmin,path_length"]
    rows += [
        f"{1000 + i},{o},{t},0.0,{r},0,0.5,9.0"
        for i, (o, t, r) in enumerate(zip(outcomes, times, returns, strict=True))
    ]
    (folder / "episodes.csv").write_text("\n".join(rows) + "\n")


def test_table1_from_fixture_runs(tmp_path):
    results = tmp_path / "table1"
    # SG-HDRL: three seeds -> mean ± sample std over seeds.
    write_run(results / "sg_hdrl_circle5", "sg_hdrl", ["success"] * 4, [10, 10, 11, 11], [10, 10, 10, 10])
    write_run(
        results / "sg_hdrl_circle5_seed1",
        "sg_hdrl",
        ["success"] * 3 + ["collision"],
        [10, 12, 12, 3],
        [10] * 3 + [-2.5],
    )
    write_run(
        results / "sg_hdrl_circle5_seed2",
        "sg_hdrl",
        ["success"] * 2 + ["timeout"] * 2,
        [11, 11, 25, 25],
        [10, 10, 0, 0],
    )
    # ORCA: one run -> bootstrap intervals over episodes.
    write_run(results / "orca_circle5", "orca", ["success", "collision"] * 2, [9, 2, 9, 2], [10, -2.5, 10, -2.5])

    summaries = collect_table1(results)
    sg = summaries["sg_hdrl"]
    assert sg["kind"] == "std" and sg["seeds"] == 3
    failures = [0.0, 25.0, 50.0]
    assert sg["value"]["failures"] == pytest.approx(25.0)
    assert sg["spread"]["failures"] == pytest.approx(np.std(failures, ddof=1))
    assert sg["value"]["return"] == pytest.approx(np.mean([10.0, (30 - 2.5) / 4, 5.0]))
    assert sg["value"]["time_avg"] == pytest.approx(np.mean([10.5, 34 / 3, 11.0]))
    orca = summaries["orca"]
    assert orca["kind"] == "ci" and orca["value"]["failures"] == pytest.approx(50.0)
    lo, hi = orca["spread"]["failures"]
    assert 0.0 <= lo < 50.0 < hi <= 100.0
    assert orca["spread"]["time_avg"] == (9.0, 9.0)  # both successes took 9 s

    out = tmp_path / "out"
    out.mkdir()
    md = table1(results, out, notes="Our words on the gaps.").read_text()
    std = np.std(failures, ddof=1)
    assert f"| SG-HDRL | sgnav (3 seeds, ± std) | 25.0 ± {std:.1f} (" in md
    assert "| | paper | 1.0 ± 1.0 (1.0 / 0.0) | 10.56 ± 0.25 / 11.00 ± 0.23 / 11.75 ± 0.14 | 5.98 ± 0.18 |" in md
    assert "| ORCA | sgnav (1 seed, [95% CI]) | 50.0 [" in md
    assert orca["spread"]["return_discounted"] == (0.0, 0.0)  # the fixture's discounted returns are all 0
    assert "LM-SARL" not in md  # no evaluation of it under results: no row
    assert "4 test episodes per evaluation (scenario seeds 1000..1003)" in md
    # SG-HDRL's 25 ± 25 % failures and 7.29 ± 2.53 return overlap the paper's 1 ± 1 % and 5.98 ± 0.18; its
    # 0.123 ± 0 m min. distance does not reach 0.15 ± 0.01, nor ORCA's 9 s [9, 9] time 10.93 ± 1.82.
    assert "- sg_hdrl failures" not in md and "- sg_hdrl return" not in md
    assert "- sg_hdrl min_dist: ours 0.123 vs paper 0.15 ± 0.01" in md and "- orca time_avg: ours 9 vs" in md
    assert md.rstrip().endswith("Our words on the gaps.")
    rows = list(csv.DictReader((out / "table1.csv").open()))
    assert [(r["method"], r["source"]) for r in rows] == [
        ("orca", "sgnav"),
        ("orca", "paper"),
        ("lm_sarl", "paper"),
        ("sg_hdrl_l", "paper"),
        ("sg_hdrl", "sgnav"),
        ("sg_hdrl", "paper"),
    ]
    assert float(rows[4]["failures"]) == pytest.approx(25.0) and rows[4]["interval"] == "std"


def test_table1_refuses_other_scenarios_and_empty_folders(tmp_path):
    with pytest.raises(ValueError, match="run the table1 sweep first"):
        collect_table1(tmp_path)
    write_run(tmp_path / "x", "sg_hdrl", ["success"], [10], [10], num_humans=8)
    with pytest.raises(ValueError, match="circle crossing with 5 humans"):
        collect_table1(tmp_path)


def test_table1_cli_refuses_overrides(tmp_path):
    with pytest.raises(SystemExit, match="takes no Hydra overrides"):
        main(["table1", "--results", str(tmp_path), "--out", str(tmp_path), "env.num_humans=8"])


def test_table1_names_and_checks_its_condition(tmp_path):
    write_run(tmp_path / "r" / "sg_hdrl_paper5", "sg_hdrl", ["success"] * 2, [10, 11], [10, 10], condition="paper")
    md = table1(tmp_path / "r", tmp_path / "out", condition="paper").read_text()
    assert md.startswith("# Table 1: circle crossing, 5 humans, the paper's diverse humans (env=paper)\n")
    with pytest.raises(ValueError, match="evaluated under condition 'paper', this table is 'circle'"):
        collect_table1(tmp_path / "r")


def cross_fixture(root):
    """Fixture evaluations in the four folders of CROSS_ROOTS: SG-HDRL with two seeds trained in each
    condition, LM-SARL with one (trained in circle only), ORCA tested under both."""
    ok = lambda n: ["success"] * n  # noqa: E731
    for (trained, tested), folder in CROSS_ROOTS.items():
        loss = 0 if trained == tested else 1  # one collision of four away from the training condition
        for seed, suffix in ((0, ""), (1, "_seed1")):
            outcomes = ok(4 - loss) + ["collision"] * loss
            times = [10 + seed + (tested == "paper")] * (4 - loss) + [3] * loss
            write_run(
                root / folder / f"sg_hdrl_{trained}5{suffix}", "sg_hdrl", outcomes, times, [10] * 4, condition=tested
            )
        if trained == "circle":
            write_run(root / folder / "lm_sarl_circle5", "lm_sarl", ok(4), [12] * 4, [10] * 4, condition=tested)
            write_run(root / folder / "orca_circle5", "orca", ["collision"] * 4, [2] * 4, [-2.5] * 4, condition=tested)


def test_cross_table_from_fixture_runs(tmp_path):
    cross_fixture(tmp_path)
    cells = cross_summaries(tmp_path)
    assert set(cells) == {("sg_hdrl", "circle"), ("sg_hdrl", "paper"), ("lm_sarl", "circle"), ("orca", None)}
    sg = cells[("sg_hdrl", "paper")]
    assert sg["paper"]["value"]["failures"] == 0.0 and sg["circle"]["value"]["failures"] == 25.0
    assert sg["circle"]["value"]["time_avg"] == pytest.approx(10.5) and sg["paper"]["value"]["time_avg"] == 11.5
    md = cross_table(tmp_path, tmp_path).read_text()
    assert md == (tmp_path / "cross.md").read_text() == cross_markdown(cells)
    assert md.startswith(
        "# Each method across conditions: circle crossing, 5 humans, 4 test episodes per "
        "evaluation (scenario seeds 1000..1003)\n"
    )
    rows = [line for line in md.splitlines() if line.startswith("| ") and "---" not in line][1:]
    assert [r.split(" | ")[:2] for r in rows] == [
        ["| ORCA", "not trained"],
        ["| LM-SARL", "CrowdNav's identical humans"],
        ["| SG-HDRL", "CrowdNav's identical humans"],
        ["| SG-HDRL", "the paper's diverse humans (env=paper)"],
    ]
    # Two seeds: mean ± sample std (both seeds 100%; times 10 and 11 s), (n) the seeds.
    assert rows[2].split(" | ")[2] == "100.0 ± 0.0 (2) / 10.50 ± 0.71 (2)"
    assert rows[3].split(" | ")[2] == "75.0 ± 0.0 (2) / 10.50 ± 0.71 (2)"
    # One seed: success % and its 95% bootstrap interval, flipped from the failures'.
    assert rows[0].split(" | ")[2] == "0.0 [0.0, 0.0] (1) / n/a"
    assert rows[1].split(" | ")[3].startswith("100.0 [100.0, 100.0] (1) / 12.00 [12.00, 12.00] (1)")
    out = list(csv.DictReader((tmp_path / "cross.csv").open()))
    assert {(r["method"], r["trained_in"], r["tested_in"]) for r in out} >= {
        ("orca", "", "paper"),
        ("sg_hdrl", "paper", "circle"),
    }
    assert len(out) == 8
    lm = next(r for r in out if r["method"] == "lm_sarl" and r["tested_in"] == "paper")
    assert float(lm["success"]) == 100.0 and lm["success_spread"] == "(100.0, 100.0)"


def test_cross_table_shows_missing_cells_and_refuses_no_evaluations(tmp_path):
    with pytest.raises(ValueError, match="run the Table 1 sweeps first"):
        cross_summaries(tmp_path)
    write_run(tmp_path / "table1" / "sg_hdrl_circle5", "sg_hdrl", ["success"], [10], [10], condition="circle")
    md = cross_markdown(cross_summaries(tmp_path))
    assert (
        "| SG-HDRL | CrowdNav's identical humans | 100.0 [100.0, 100.0] (1) / 10.00 [10.00, 10.00] (1) | "
        "not evaluated / not evaluated |" in md
    )
    write_run(tmp_path / "paper" / "sg_hdrl_circle5", "sg_hdrl", ["success"], [10], [10], condition="circle")
    with pytest.raises(ValueError, match="evaluated under condition 'circle', this table is 'paper'"):
        cross_summaries(tmp_path)


def test_table1_social_columns_in_the_csv_and_their_own_table(tmp_path):
    results = tmp_path / "table1"
    for seed, (spl, ttc) in enumerate(((0.8, 1.5), (0.9, 2.5))):
        social = {"spl_mean": spl, "min_ttc_median": ttc, "intimate_share_mean": 0.1, "jerk_mean": 2.0}
        write_run(results / f"sg_hdrl_circle5_seed{seed}", "sg_hdrl", ["success"] * 2, [10, 11], [10, 10], **social)
    write_run(results / "orca_circle5", "orca", ["success", "collision"], [9, 2], [10, -2.5])  # written before
    out = tmp_path / "out"
    table1(results, out)
    rows = {(r["method"], r["source"]): r for r in csv.DictReader((out / "table1.csv").open())}
    sg = rows[("sg_hdrl", "sgnav")]
    assert float(sg["spl"]) == pytest.approx(0.85)
    assert float(sg["spl_spread"]) == pytest.approx(np.std([0.8, 0.9], ddof=1))
    assert float(sg["intimate"]) == pytest.approx(10.0) and float(sg["min_ttc"]) == pytest.approx(2.0)
    assert rows[("orca", "sgnav")]["spl"] == "" and rows[("sg_hdrl", "paper")]["spl"] == ""
    social = (out / "table1_social.md").read_text()
    assert "| SG-HDRL | 0.850 ± 0.071 | n/a | 2.00 ± 0.00 | n/a | 2.00 ± 0.71 | 10.0 ± 0.0 |" in social
    assert "| ORCA | n/a | n/a |" in social  # its metrics.json has no social metrics: not zeros

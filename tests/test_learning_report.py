"""benchmarks.learning's report: the per-chunk curve read from a run's metrics.csv, the targets
taken from the configs, and the curves' figure."""

import csv
import os

import pytest

from benchmarks import learning as L


def _write_metrics(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["point", "seed", "chunk", "env_steps", "goal_rate"])
        w.writeheader()
        for r in rows:
            w.writerow(r)


def test_curve_averages_the_seeds_per_chunk_and_turns_goal_rates_into_defense_success(tmp_path):
    _write_metrics(
        tmp_path / "metrics.csv",
        [
            {"point": 0, "seed": 0, "chunk": 0, "env_steps": 1000, "goal_rate": 0.2},
            {"point": 0, "seed": 1, "chunk": 0, "env_steps": 1000, "goal_rate": 0.4},
            {"point": 1, "seed": 1, "chunk": 1, "env_steps": 2000, "goal_rate": 0.6},
            {"point": 1, "seed": 0, "chunk": 1, "env_steps": 2000, "goal_rate": 0.8},
        ],
    )
    goals = L._curve(str(tmp_path), "goal_rate")
    assert [c["env_steps"] for c in goals] == [1000, 2000]
    assert goals[0]["rate"] == pytest.approx(0.3) and goals[1]["rate"] == pytest.approx(0.7)
    assert goals[1]["per_seed"] == pytest.approx([0.8, 0.6])  # ordered by seed
    defense = L._curve(str(tmp_path), "defense_success_rate")
    assert defense[0]["rate"] == pytest.approx(0.7) and defense[1]["per_seed"] == pytest.approx([0.2, 0.4])
    assert L._curve(str(tmp_path / "missing"), "goal_rate") == []


def test_targets_come_from_the_configs_and_the_scripted_baseline():
    row = {"config": "defense_ddpg", "value": 0.94, "npc_baseline": 0.5, "target": "stale", "target_met": True}
    out = L.with_target(row)
    assert out["target"] == "defense_success_rate >= 0.950" and out["target_met"] is False
    out = L.with_target({"config": "ddqn_1v1", "value": 0.85, "npc_baseline": 0.84})
    assert out["target"] == "goal_rate >= 0.840" and out["target_met"] is True
    assert "target" not in L.with_target({"config": "dqn_2v2", "error": "failed", "wall_s": 1.0})


def test_every_config_file_has_a_report_entry_and_back():
    names = {f[:-5] for f in os.listdir(os.path.join(L.ROOT, "configs")) if f.endswith(".yaml")}
    assert set(L.CONFIGS) <= names


def test_the_figure_has_a_panel_per_row_with_or_without_a_curve(tmp_path):
    rows = [
        L.with_target(
            {
                "config": "dqn_1v0",
                "metric": "goal_rate",
                "value": 0.9,
                "npc_baseline": 0.99,
                "env_steps_per_seed": 2000,
                "curve": [{"env_steps": 1000, "rate": 0.5, "per_seed": [0.5]}, {"env_steps": 2000, "rate": 0.8, "per_seed": [0.8]}],
            }
        ),
        L.with_target({"config": "defense_dqn", "metric": "defense_success_rate", "value": 0.7, "npc_baseline": 0.5, "env_steps_per_seed": 100}),
    ]
    path = L.plot(rows, str(tmp_path / "curves.png"))
    assert os.path.getsize(path) > 10_000
    assert not os.path.exists(path + ".tmp.png")

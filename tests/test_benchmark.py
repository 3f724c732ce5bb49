from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from sb3_latent_bonus.cli import main
from sb3_latent_bonus.envs.tasks import task_split
from sb3_latent_bonus.experiments.benchmark import (
    PRESETS,
    BenchmarkConfig,
    _duration_text,
    _ratio_text,
    _ratios,
    aggregate,
    config_with,
    markdown_table,
    report_benchmark,
    run_benchmark,
)
from sb3_latent_bonus.experiments.run import METHODS

TINY = BenchmarkConfig(
    methods=["latent", "oracle", "none"],
    n_prior=2,
    prior_steps=600,
    encoder_epochs=1,
    n_new=1,
    seeds=2,
    total_steps=256,
    n_envs=2,
    n_steps=64,
)


def test_benchmark_writes_outputs_and_resumes(tmp_path: Path) -> None:
    messages: list[str] = []
    summary = run_benchmark(TINY, tmp_path, n_jobs=2, progress=messages.append)
    assert "6 runs, 0 already done, 6 to go" in " ".join(messages)
    finished = [m for m in messages if m.startswith("[runs] ") and ": final success " in m]
    assert len(finished) == 6
    assert all(" left)" in m for m in finished[:-1]) and " left)" not in finished[-1]  # a time estimate until the last
    for name in ("results.json", "table.md", "success_curves.png", "config.json", "encoder.pt"):
        assert (tmp_path / name).stat().st_size > 0
    assert set(summary["methods"]) == {"latent", "oracle", "none"}
    assert set(summary["probability_of_improvement_latent_over"]) == {"oracle", "none"}
    assert len(summary["runs"]) == 6
    table = (tmp_path / "table.md").read_text()
    assert "| latent |" in table and "IQM" in table
    messages.clear()
    again = run_benchmark(TINY, tmp_path, n_jobs=2, progress=messages.append)
    assert "6 runs, 6 already done, 0 to go" in " ".join(messages)
    assert again["runs"] == summary["runs"]


def test_duration_text() -> None:
    assert _duration_text(39.6) == "about 40 s"
    assert _duration_text(7 * 60 + 20) == "about 7 min"
    assert _duration_text(2 * 3600 + 5 * 60 + 10) == "about 2 h 05 min"


def test_config_round_trip_and_overrides(tmp_path: Path) -> None:
    saved = json.loads(json.dumps(TINY.__dict__))
    assert BenchmarkConfig.from_dict(saved) == TINY
    assert config_with("paper", {"seeds": 7}).seeds == 7
    assert PRESETS["paper"].n_new == 10 and PRESETS["paper"].seeds >= 5 and PRESETS["paper"].methods == list(METHODS)
    with pytest.raises(ValueError, match="unknown benchmark settings"):
        config_with("quick", {"sedes": 3})
    with pytest.raises(ValueError, match="preset must be one of"):
        config_with("huge", {})
    with pytest.raises(ValueError, match="methods must be among"):
        BenchmarkConfig(methods=["magic"])


def test_cli_benchmark_reads_a_yaml_config(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = tmp_path / "bench.yaml"
    cfg.write_text("methods: [oracle, none]\nn_new: 1\nseeds: 1\ntotal_steps: 128\nn_envs: 2\nn_steps: 64\n")
    assert main(["benchmark", "--config", str(cfg), "--out", str(tmp_path / "b"), "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    assert "| oracle |" in out and "table:" in out
    assert json.loads((tmp_path / "b" / "config.json").read_text())["methods"] == ["oracle", "none"]
    assert main(["benchmark", "--config", str(tmp_path / "missing.yaml")]) == 2
    assert "--config: no such file" in capsys.readouterr().err


def test_report_aggregates_complete_tasks_only_and_refuses_other_settings(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    one_seed = replace(TINY, seeds=1, methods=["oracle", "none"])
    run_benchmark(one_seed, tmp_path, n_jobs=1, progress=lambda _: None)
    grown = replace(one_seed, n_new=2)  # the second task has no runs yet
    summary = report_benchmark(grown, tmp_path)
    assert (summary["tasks_done"], summary["runs_done"], summary["runs_total"]) == (1, 2, 4)
    assert "partial: 1 of 2 tasks complete" in (tmp_path / "table.md").read_text()
    with pytest.raises(ValueError, match=r"no new task .* has all its 2 seeds"):
        report_benchmark(replace(one_seed, seeds=2), tmp_path)
    with pytest.raises(ValueError, match=r"other settings .* use another --out"):
        run_benchmark(grown, tmp_path, n_jobs=1, progress=lambda _: None)
    assert main(["benchmark", "--out", str(tmp_path), "--report-only"]) == 0
    assert "TRPO, 1 new task x 1 seed, 256 steps per run (2 envs x 64 steps);" in capsys.readouterr().out
    assert main(["benchmark", "--out", str(tmp_path / "nothing"), "--report-only"]) == 2
    assert "is " in capsys.readouterr().err


def test_ratios_of_iqm() -> None:
    methods = {m: {"final_success": {"iqm": v}} for m, v in (("latent", 0.5), ("oracle", 0.25), ("none", 0.0))}
    assert _ratios(methods) == {"oracle": 2.0, "none": None}
    assert _ratio_text("none", {"latent_iqm_ratio_over": _ratios(methods), "methods": methods}) == "inf (method 0)"


def test_the_solve_example_config_is_the_paper_preset_on_latent_and_oracle() -> None:
    import yaml

    path = Path(__file__).parents[1] / "examples" / "solve_500k.yaml"
    config = config_with("paper", yaml.safe_load(path.read_text()))
    assert config.methods == ["latent", "oracle"] and config.total_steps == 500_000
    assert (config.prior_steps, config.encoder_epochs) == (
        PRESETS["paper"].prior_steps,
        PRESETS["paper"].encoder_epochs,
    )


def _fake(method: str, seed: int, success: float, first: int | None) -> dict[str, object]:
    return {
        "run_id": f"{method}-{seed}",
        "spec": {"method": method, "seed": seed, "task_id": 7},
        "final_success": success,
        "final_return": 10 * success,
        "steps_to_first_success": first,
        "seconds": 1.0,
    }


def test_aggregate_on_a_hand_computed_table() -> None:
    config = BenchmarkConfig(methods=["latent", "none"], n_new=1, seeds=4, total_steps=100)
    results = [_fake("latent", s, v, f) for s, (v, f) in enumerate([(0.0, None), (0.2, 50), (0.9, 10), (0.4, 20)])] + [
        _fake("none", s, v, f) for s, (v, f) in enumerate([(0.0, None), (0.0, None), (0.1, 90), (0.0, 80)])
    ]
    summary = aggregate(results, config)
    latent, none = summary["methods"]["latent"], summary["methods"]["none"]
    assert latent["final_success"]["iqm"] == pytest.approx(0.3)  # middle two of 0, .2, .4, .9
    assert latent["final_success_mean"]["mean"] == pytest.approx(0.375)
    assert latent["steps_to_first_success"]["iqm"] == pytest.approx(35.0)  # never counts as 100
    assert (latent["solved_fraction"], latent["ever_succeeded_fraction"]) == (0.25, 0.75)
    low, high = latent["solved_fraction_ci95"]  # resampling 4 runs of which 1 solved
    assert 0.0 == low < 0.25 < high <= 0.75 and none["solved_fraction_ci95"] == [0.0, 0.0]
    assert (none["final_success"]["iqm"], none["ever_succeeded_fraction"]) == (0.0, 0.5)
    # pairs: 0 vs (0,0,.1,0): 1.5; .2: 4; .9: 4; .4: 4 -> 13.5 / 16
    assert summary["probability_of_improvement_latent_over"]["none"] == pytest.approx(13.5 / 16)
    assert summary["latent_iqm_ratio_over"] == {"none": None}
    assert summary["per_task_mean_final_success"] == {"7": {"latent": pytest.approx(0.375), "none": 0.025}}
    assert "| 7 | 0.375 | 0.025 |" in markdown_table(summary)
    assert "| none | 0.000 [" in markdown_table(summary) and "inf (method 0)" in markdown_table(summary)


def test_a_grid_on_local_ray_matches_the_process_pool(tmp_path: Path) -> None:
    pytest.importorskip("ray")
    config = replace(TINY, methods=["oracle", "none"], seeds=2, total_steps=512, algo="ppo", task_set="validation")
    keys = ("run_id", "final_success", "final_return", "steps_to_first_success", "n_episodes", "curve")
    results = {}
    for backend in ("process", "ray"):
        run_benchmark(config, tmp_path / backend, n_jobs=2, progress=lambda _: None, backend=backend)
        runs = sorted((tmp_path / backend / "runs").glob("*/results.json"))
        results[backend] = [{k: json.loads(p.read_text())[k] for k in keys} for p in runs]
    assert len(results["ray"]) == 4 and results["ray"] == results["process"]
    assert {r["run_id"] for r in results["ray"]} == {
        f"ppo-{m}-task2000000-seed{s}" for m in ("oracle", "none") for s in (0, 1)
    }


def test_unknown_backend_is_refused_before_any_work(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="backend must be one of"):
        run_benchmark(TINY, tmp_path, backend="slurm")
    assert not (tmp_path / "config.json").exists()


def test_validation_grids_use_validation_task_ids() -> None:
    from sb3_latent_bonus.experiments.benchmark import run_specs

    specs = run_specs(replace(TINY, methods=["none"], n_new=2, seeds=1, task_set="validation"), None)
    assert [s.task_id for s in specs] == [2_000_000, 2_000_001]
    with pytest.raises(ValueError, match="task_set must be one of"):
        replace(TINY, task_set="test")


def test_demo_runs_the_grid_then_the_exploration_study(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from sb3_latent_bonus.experiments import benchmark

    monkeypatch.setitem(benchmark.PRESETS, "quick", replace(TINY, seeds=1))
    args = [
        "demo",
        "--out",
        str(tmp_path / "demo"),
        "--jobs",
        "1",
        "--explore-steps",
        "2048",
        "--explore-episodes",
        "2",
        "--explore-seeds",
        "2",
    ]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "object moved in" in out and "demo finished" in out
    explored = json.loads((tmp_path / "demo" / "explore" / "exploration.json").read_text())
    assert set(explored["methods"]) == {"oracle", "latent", "full"} and explored["episodes"] == 2
    assert explored["seeds"] == [0, 1] and explored["tasks"] == list(task_split(0, TINY.n_new).new)
    assert all(s["n_policies"] == 2 * TINY.n_new for s in explored["methods"].values())
    assert (tmp_path / "demo" / "table.md").exists() and (tmp_path / "demo" / "explore" / "exploration.png").exists()


@pytest.mark.parametrize(
    "path", sorted(Path(__file__).resolve().parents[1].glob("examples/**/*.yaml")), ids=lambda p: p.name
)
def test_every_example_config_is_a_valid_grid(path: Path) -> None:
    import yaml

    config = config_with("paper", yaml.safe_load(path.read_text()))
    assert config.n_new >= 1 and set(config.methods) <= set(METHODS)
    for method in config.methods:  # a run checks its callbacks' arguments
        config.run_spec(method, 2_000_000, 0, "encoder.pt")


def test_env_kwargs_reach_every_run_and_the_prior_collection(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from sb3_latent_bonus.envs import collect
    from sb3_latent_bonus.experiments.benchmark import run_specs

    config = replace(TINY, env_kwargs={"reward_type": "binary"})
    assert BenchmarkConfig.from_dict(json.loads(json.dumps(config.__dict__))) == config
    assert {json.dumps(s.env_kwargs) for s in run_specs(config, "enc.pt")} == {'{"reward_type": "binary"}'}
    seen: dict[str, object] = {}

    def fake_collect(*args: object, **kwargs: object) -> None:
        seen.update(kwargs)
        raise KeyboardInterrupt  # stop before the encoder

    monkeypatch.setattr(collect, "collect_prior_tasks", fake_collect)
    with pytest.raises(KeyboardInterrupt):
        run_benchmark(config, tmp_path, n_jobs=1)
    assert seen["env_kwargs"] == {"reward_type": "binary"}
    with pytest.raises(ValueError, match="env_kwargs must not set task_id"):
        replace(TINY, env_kwargs={"task_id": 3})


def test_the_table_names_the_callbacks_and_the_keyword_settings() -> None:
    from dataclasses import asdict

    plain = BenchmarkConfig(methods=["latent"], n_new=1, seeds=1, total_steps=100)
    results = [_fake("latent", 0, 0.5, 10)]
    header = markdown_table(aggregate(results, plain)).splitlines()[0]
    assert "(8 envs x 256 steps);" in header
    for config, text in (
        (
            replace(plain, self_imitation={}, rollout_schedule={"n_steps": 128}),
            "(8 envs x 256 steps, 128 steps after the first success, self-imitation of 4 steps per update);",
        ),
        (
            replace(plain, self_imitation={"n_updates": 64}, rollout_schedule={"n_steps": 64, "n_successes": 3}),
            "(8 envs x 256 steps, 64 steps after 3 successes, self-imitation of 64 steps per update);",
        ),
        (
            replace(plain, action_std_cap={"max_std": 1.0, "n_successes": 1}),
            "(8 envs x 256 steps, action std at most 1 after the first success);",
        ),
        (replace(plain, action_std_cap={"max_std": 0.5}), "(8 envs x 256 steps, action std at most 0.5);"),
        (
            replace(plain, success_settings={"settings": {"learning_rate": 0.001, "clip_range": 0.4}}),
            "(8 envs x 256 steps, learning_rate 0.001, clip_range 0.4 after the first success);",
        ),
        (
            replace(plain, self_imitation={"n_updates": 64, "keep_best": 10}),
            "(8 envs x 256 steps, self-imitation of 64 steps per update of the 10 best episodes);",
        ),
        (
            replace(plain, algo_kwargs={"policy_kwargs": {"log_std_init": 0.5}}, env_kwargs={"reward_type": "binary"}),
            '(8 envs x 256 steps, algo_kwargs {"policy_kwargs": {"log_std_init": 0.5}}, '
            'env_kwargs {"reward_type": "binary"});',
        ),
        (replace(plain, encoder_kwargs={"latent_dim": 2}), '(8 envs x 256 steps, encoder_kwargs {"latent_dim": 2});'),
        (
            replace(plain, entropy_beta=0.05, entropy_bounded=True),
            "(8 envs x 256 steps, action-entropy beta 0.05, "
            "the action-entropy bonus of the action squashed into the box);",
        ),
    ):
        summary = aggregate(results, config)
        assert summary["config"] == asdict(config)
        assert text in markdown_table(summary).splitlines()[0]


def test_encoder_kwargs_name_train_encoder_arguments_and_reach_the_training(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import inspect

    from sb3_latent_bonus.encoder import train_encoder
    from sb3_latent_bonus.envs import collect
    from sb3_latent_bonus.experiments import pipeline
    from sb3_latent_bonus.experiments.benchmark import ENCODER_KWARGS

    assert {"latent_dim", "hidden", "head_hidden", "lr", "seed"} <= set(ENCODER_KWARGS)
    assert set(ENCODER_KWARGS) <= set(inspect.signature(train_encoder).parameters)
    assert not {"dataset", "epochs", "input_indices", "progress"} & set(ENCODER_KWARGS)
    with pytest.raises(ValueError, match=r"encoder_kwargs has unknown keys \['epochs'\].*encoder_epochs"):
        replace(TINY, encoder_kwargs={"epochs": 3})
    config = replace(TINY, encoder_kwargs={"latent_dim": 2, "hidden": [32]})
    assert BenchmarkConfig.from_dict(json.loads(json.dumps(config.__dict__))) == config
    seen: dict[str, object] = {}

    def fake_train(*args: object, **kwargs: object) -> None:
        seen.update(kwargs)
        raise KeyboardInterrupt  # stop before the runs

    monkeypatch.setattr(collect, "collect_prior_tasks", lambda *a, **k: None)
    monkeypatch.setattr(pipeline, "train_encoder_files", fake_train)
    with pytest.raises(KeyboardInterrupt):
        run_benchmark(config, tmp_path, n_jobs=1)
    assert (seen["latent_dim"], seen["hidden"], seen["epochs"]) == (2, [32], TINY.encoder_epochs)


def test_an_encoder_file_of_other_sizes_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from sb3_latent_bonus.encoder import MultiHeadRewardNet
    from sb3_latent_bonus.experiments import benchmark

    MultiHeadRewardNet(obs_dim=5, n_tasks=2).save(tmp_path / "encoder.pt")  # the defaults: 4, 64-64, 64
    with pytest.raises(ValueError, match=r"has latent_dim=4 but the grid's encoder_kwargs ask for latent_dim=2"):
        run_benchmark(replace(TINY, encoder_kwargs={"latent_dim": 2}), tmp_path, n_jobs=1)
    with pytest.raises(ValueError, match=r"has hidden=\[64, 64\] but .* ask for hidden=\[32\]"):
        benchmark._check_encoder_sizes(tmp_path / "encoder.pt", {"hidden": (32,)})
    benchmark._check_encoder_sizes(tmp_path / "encoder.pt", {})
    benchmark._check_encoder_sizes(tmp_path / "encoder.pt", {"hidden": (64, 64), "lr": 3e-4})

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

import sb3_latent_bonus
from sb3_latent_bonus.data import PriorTaskDataset, RolloutWriter
from sb3_latent_bonus.encoder import (
    EncoderFeatures,
    MultiHeadRewardNet,
    plot_history,
    train_encoder,
    training_environment,
)
from sb3_latent_bonus.features import feature_map_from_dict
from sb3_latent_bonus.inspect_encoder import auc, inspect_feature_map, probe_r2
from sb3_latent_bonus.serialization import FormatError, save_state
from sb3_latent_bonus.wrappers import LatentEntropyBonusWrapper

CENTRES = [(-0.5, -0.5), (0.5, 0.5), (-0.5, 0.5), (0.5, -0.5), (0.0, 0.0)]


def synthetic_dataset(root: Path, n: int = 4000, seed: int = 0) -> PriorTaskDataset:
    """10-d states; task k rewards being within 0.35 of CENTRES[k] in dims 0-1 only."""
    rng = np.random.default_rng(seed)
    for k, centre in enumerate(CENTRES):
        w = RolloutWriter(root / f"task_{k}", k, (10,), chunk_size=n)
        x = rng.uniform(-1, 1, size=(n, 10)).astype(np.float32)
        d = np.linalg.norm(x[:, :2] - np.float32(centre), axis=1)
        r = np.where(d < 0.35, 1.0 - d / 0.35, 0.0)
        w.start_episodes()
        for i in range(n):
            w.add(x[i : i + 1], r[i : i + 1], np.array([False]), np.array([False]))
        w.close()
    return PriorTaskDataset(root)


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> tuple[MultiHeadRewardNet, PriorTaskDataset]:
    ds = synthetic_dataset(tmp_path_factory.mktemp("synthetic"))
    net, _history = train_encoder(
        ds, latent_dim=2, hidden=(32, 32), head_hidden=16, epochs=12, steps_per_epoch=60, batch_size=128, seed=0
    )
    return net, ds


def test_probe_finds_the_two_reward_dimensions_and_not_the_rest(trained: tuple) -> None:
    net, ds = trained
    states = np.concatenate([t.obs for t in ds.tasks])[:5000]
    factors = {f"x{i}": slice(i, i + 1) for i in range(10)}
    report = inspect_feature_map(net.feature_map(), states, factors, seed=0)
    relevant = report.sensitivity_share["x0"] + report.sensitivity_share["x1"]
    assert relevant > 0.8
    for i in range(2):
        assert report.r2_shuffled[f"x{i}"] > 0.8
    for i in range(2, 10):
        assert report.r2_shuffled[f"x{i}"] < 0.2
        assert report.sensitivity_share[f"x{i}"] < 0.05


def test_heads_predict_their_own_tasks_reward(trained: tuple) -> None:
    net, ds = trained
    with torch.no_grad():
        for k, log in enumerate(ds.tasks):
            _, pred = net(torch.as_tensor(log.obs[:2000]))
            assert auc(pred[:, k].numpy(), log.reward[:2000] > 0) > 0.95


def test_save_load_round_trip_and_feature_map_in_numpy_matches_torch(trained: tuple, tmp_path: Path) -> None:
    net, ds = trained
    path = net.save(tmp_path / "enc.pt")
    loaded = MultiHeadRewardNet.load(path)
    assert repr(loaded) == repr(net)
    assert loaded.extra["task_ids"] == [0, 1, 2, 3, 4]
    assert loaded.extra["trained_with"] == training_environment()
    assert loaded.extra["trained_with"]["PyTorch"] == torch.__version__
    assert loaded.extra["trained_with"]["sb3-latent-bonus"] == sb3_latent_bonus.__version__
    obs = ds.tasks[0].obs[:50]
    fm = EncoderFeatures.load(path)
    np.testing.assert_allclose(fm(obs), fm.to_torch(obs).numpy(), rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(fm(obs), net.feature_map()(obs), rtol=1e-12)
    rebuilt = feature_map_from_dict(fm.to_dict())
    np.testing.assert_array_equal(rebuilt(obs), fm(obs))
    z = fm(np.concatenate([t.obs for t in ds.tasks]))
    assert z.std(0) == pytest.approx([0.5, 0.5], rel=0.05)  # scaled to the spread of positions


def test_encoder_for_another_observation_size_fails_at_wrap_time(trained: tuple, tmp_path: Path) -> None:
    from toy_envs import CounterEnv

    net, _ = trained
    path = net.save(tmp_path / "enc.pt")
    with pytest.raises(ValueError, match="built for observations of size 10, but the env's observations have size 2"):
        LatentEntropyBonusWrapper(CounterEnv(), encoder=str(path))


def test_loading_refuses_other_files(tmp_path: Path) -> None:
    torch.save({"state": 1}, tmp_path / "x.pt")
    with pytest.raises(FormatError, match="not a reward_encoder file"):
        MultiHeadRewardNet.load(tmp_path / "x.pt")
    save_state(tmp_path / "v9.pt", "reward_encoder", 9, {})
    with pytest.raises(FormatError, match="format version 9"):
        MultiHeadRewardNet.load(tmp_path / "v9.pt")


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda c: c.update(hidden=[1_000_000, 1_000_000]), "config implies .* stored numbers but its weights hold"),
        (lambda c: c.update(n_tasks=-3), "not non-negative ints"),
        (lambda c: c.pop("latent_dim"), "config has keys"),
    ],
)
def test_a_stored_config_is_checked_before_anything_is_allocated(
    trained: tuple, tmp_path: Path, edit: object, match: str
) -> None:
    net, _ = trained
    state = {"config": dict(net.config), "state_dict": net.state_dict(), "extra": {}}
    edit(state["config"])  # type: ignore[operator]
    with pytest.raises(FormatError, match=match):
        MultiHeadRewardNet.from_state(state)
    assert (
        MultiHeadRewardNet.from_state({"config": dict(net.config), "state_dict": net.state_dict()}).config == net.config
    )


def test_input_indices_and_bad_arguments(trained: tuple, tmp_path: Path) -> None:
    _, ds = trained
    net, history = train_encoder(ds, latent_dim=2, hidden=(8,), epochs=1, steps_per_epoch=2, input_indices=[0, 1, 2])
    assert net.input_index.tolist() == [0, 1, 2]
    assert plot_history(history, tmp_path / "loss.png").stat().st_size > 1000
    with pytest.raises(ValueError, match="input_indices"):
        MultiHeadRewardNet(10, 2, input_indices=[12])
    with pytest.raises(ValueError, match="rewarded_fraction"):
        train_encoder(ds, rewarded_fraction=1.0)


def test_probe_and_auc_exact_small_cases() -> None:
    rng = np.random.default_rng(0)
    z = rng.normal(size=(500, 1))
    assert probe_r2(z, 2 * z[:, 0] ** 2, rng) == pytest.approx(1.0, abs=1e-6)
    assert abs(probe_r2(z, rng.normal(size=500), rng)) < 0.05
    assert auc(np.array([0.1, 0.4, 0.35, 0.8]), np.array([0, 0, 1, 1])) == 0.75
    assert auc(np.array([1.0, 1.0]), np.array([0, 1])) == 0.5


def test_own_heads_equal_each_task_column_of_all_heads(trained: tuple) -> None:
    net, _ = trained
    z = torch.randn(5, 7, 2)
    everything = net.heads(z.reshape(-1, 2)).reshape(5, 7, 5)
    own = net.own_heads(z)
    expected = torch.stack([everything[k, :, k] for k in range(5)])
    torch.testing.assert_close(own, expected, rtol=1e-6, atol=1e-6)


def test_input_specs_name_factors_or_indices() -> None:
    from sb3_latent_bonus.encoder import input_indices_from_spec

    factors = {"goal": [4, 5], "agent": [0, 1]}
    assert input_indices_from_spec("all", 6, factors) is None
    assert input_indices_from_spec("no-agent", 6, factors) == [2, 3, 4, 5]
    assert input_indices_from_spec("0:2,4", 6) == [0, 1, 4]
    with pytest.raises(ValueError, match="name no factor 'goal'"):
        input_indices_from_spec("no-goal", 6, None)
    with pytest.raises(ValueError, match="got 'x'"):
        input_indices_from_spec("0:2,x", 6)

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize
from toy_envs import CounterEnv

from sb3_latent_bonus import VAERetrainCallback, VecLatentEntropyBonus
from sb3_latent_bonus.bonus import BonusModel, load_bonus_file
from sb3_latent_bonus.features import IdentityFeatures
from sb3_latent_bonus.novelty import (
    NOVELTY_MODELS,
    RE3Novelty,
    RNDNovelty,
    kth_neighbour_distances,
    make_novelty_model,
)


def test_kth_neighbour_distances_by_hand() -> None:
    y = np.array([[0.0, 0.0], [3.0, 4.0], [0.0, 1.0], [6.0, 8.0]])
    # distances: 0-1 5, 0-2 1, 0-3 10, 1-2 sqrt(18), 1-3 5, 2-3 sqrt(36+49)
    np.testing.assert_allclose(kth_neighbour_distances(y, k=1), [1.0, math.sqrt(18), 1.0, 5.0])
    np.testing.assert_allclose(kth_neighbour_distances(y, k=2), [5.0, 5.0, math.sqrt(18), math.sqrt(85)])
    np.testing.assert_allclose(kth_neighbour_distances(y, k=3), [10.0, 5.0, math.sqrt(85), 10.0])
    # chunks give the same answer
    big = np.random.default_rng(0).normal(size=(300, 5))
    np.testing.assert_allclose(kth_neighbour_distances(big, 3, chunk=7), kth_neighbour_distances(big, 3))
    with pytest.raises(ValueError, match="needs more than k=3 rows, got 3"):
        kth_neighbour_distances(big[:3], 3)


def test_re3_scores_log_one_plus_the_kth_distance_of_its_random_embedding() -> None:
    model = RE3Novelty(2, embedding_dim=4, k=1, seed=1)
    z = np.array([[0.0, 0.0], [0.1, 0.0], [2.0, 2.0]])
    y = model.encoder(z)
    expected = [np.log1p(min(np.linalg.norm(y[i] - y[j]) for j in range(3) if j != i)) for i in range(3)]
    np.testing.assert_allclose(model.score(z), expected)
    assert model.score(z)[2] > model.score(z)[0]  # the isolated state is the novel one
    assert math.isnan(model.fit(z)) and model.n_fits == 1
    with pytest.raises(ValueError, match="rollout scoring"):
        model.score(z[:1])


def test_rnd_gradients_match_torch_autograd() -> None:
    model = RNDNovelty(3, output_dim=4, hidden=(5,), seed=0)
    rng = np.random.default_rng(0)
    x, y = rng.normal(size=(7, 3)), rng.normal(size=(7, 4))
    loss, grads = model.loss_and_grads(x, y)
    params = [torch.tensor(p, requires_grad=True) for p in model.predictor.params]
    h = torch.relu(torch.tensor(x) @ params[0] + params[1])
    out = h @ params[2] + params[3]
    torch_loss = ((out - torch.tensor(y)) ** 2).sum(1).mean()
    torch_loss.backward()
    assert loss == pytest.approx(float(torch_loss.detach()))
    for g, p in zip(grads, params):
        np.testing.assert_allclose(g, p.grad.numpy(), rtol=1e-10, atol=1e-12)


def test_rnd_predictor_loss_falls_on_a_fixed_batch_and_rare_states_score_higher() -> None:
    model = RNDNovelty(2, seed=0)
    z = np.random.default_rng(0).normal(0, 0.1, size=(512, 2))
    losses = [model.fit(z) for _ in range(15)]
    assert losses[-1] < 0.2 * losses[0]
    assert all(b <= a * 1.05 for a, b in itertools.pairwise(losses))
    assert model.score(np.array([[3.0, -3.0]]))[0] > 5 * model.score(z).mean()
    np.testing.assert_allclose(model.obs_rms.mean, z.mean(0), atol=1e-3)  # normaliser fitted on the data


@pytest.mark.parametrize("kind", ["rnd", "re3", "vae"])
def test_bonus_models_round_trip_and_continue_identically(kind: str, tmp_path: Path) -> None:
    model = BonusModel(IdentityFeatures(2), density=kind)
    rng = np.random.default_rng(0)
    model.bonus(rng.normal(size=(64, 2)))
    model.fit()
    model.save(tmp_path / "b.pt")
    loaded, _ = load_bonus_file(tmp_path / "b.pt")
    assert loaded.density_kind == kind and type(loaded.density) is NOVELTY_MODELS[kind]
    obs = rng.normal(size=(32, 2))
    np.testing.assert_array_equal(model.bonus(obs), loaded.bonus(obs))
    model.fit()
    loaded.fit()
    np.testing.assert_array_equal(model.bonus(obs), loaded.bonus(obs))


@pytest.mark.parametrize("kind", ["rnd", "re3"])
def test_through_the_vec_wrapper_and_callback_the_bonus_reaches_the_rewards(kind: str) -> None:
    venv = VecLatentEntropyBonus(DummyVecEnv([CounterEnv, CounterEnv]), encoder=None, density=kind, beta=1.0)
    algo = PPO("MlpPolicy", VecNormalize(venv), n_steps=20, batch_size=20, n_epochs=1, seed=0, device="cpu")
    algo.learn(80, callback=VAERetrainCallback())
    assert venv.bonus_model.density_kind == kind and venv.bonus_model.iteration == 2
    assert venv.bonus_model.density.n_fits == 2


def test_wrong_order_with_vecnormalize_is_refused_for_rnd_too() -> None:
    with pytest.raises(ValueError, match=r"VecNormalize\(VecLatentEntropyBonus\(venv"):
        VecLatentEntropyBonus(VecNormalize(DummyVecEnv([CounterEnv])), encoder=None, density="rnd")


def test_re3_refuses_per_step_scoring() -> None:
    venv = VecLatentEntropyBonus(DummyVecEnv([CounterEnv]), encoder=None, density="re3", scoring="step")
    model = venv.bonus_model
    model.bonus(np.zeros((8, 2)))
    model.fit()
    venv.reset()
    with pytest.raises(ValueError, match="rollout scoring"):
        venv.step(np.zeros((1, 1)))


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: BonusModel(IdentityFeatures(2), density="ngu"), "density must be one of"),
        (lambda: BonusModel(IdentityFeatures(2), density=object()), "has no"),
        (lambda: make_novelty_model("rnd", 2, widths=3), "density_kwargs do not fit density='rnd'"),
        (lambda: RNDNovelty(2, output_dim=0), "output_dim must be an int >= 1"),
        (lambda: RNDNovelty(2, lr=0), "lr must be > 0"),
        (lambda: RNDNovelty(2, obs_clip=-1), "obs_clip must be > 0"),
        (lambda: RE3Novelty(2, k=0), "k must be an int >= 1"),
        (lambda: RE3Novelty(2, activation="gelu"), "activation must be one of"),
        (lambda: RNDNovelty(2).fit(np.zeros((3, 5))), r"z must have shape \(n, 2\)"),
        (lambda: RE3Novelty(2).score(np.full((9, 2), np.nan)), "z"),
    ],
)
def test_bad_arguments_name_the_parameter(make: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        make()  # type: ignore[operator]

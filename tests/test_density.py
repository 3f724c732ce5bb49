from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from sb3_latent_bonus.density import VAEDensity
from sb3_latent_bonus.numpy_nn import Adam, NumpyMLP
from sb3_latent_bonus.serialization import load_state, save_state


def _torch_mlp(x: torch.Tensor, params: list[torch.Tensor], act: str) -> torch.Tensor:
    fn = {"relu": torch.relu, "tanh": torch.tanh, "elu": torch.nn.functional.elu}[act]
    n = len(params) // 2
    for i in range(n):
        x = x @ params[2 * i] + params[2 * i + 1]
        if i < n - 1:
            x = fn(x)
    return x


@pytest.mark.parametrize("activation", ["relu", "tanh", "elu"])
@pytest.mark.parametrize("decoder_std", [0.05, None])
def test_loss_and_gradients_match_torch_autograd(activation: str, decoder_std: float | None) -> None:
    vae = VAEDensity(3, latent_dim=2, hidden=(7, 5), activation=activation, decoder_std=decoder_std, seed=3)
    rng = np.random.default_rng(1)
    z, eps = rng.normal(size=(11, 3)), rng.normal(size=(11, 2))
    loss, grads = vae.loss_and_grads(z, eps)
    params = [torch.tensor(p, requires_grad=True) for p in vae.optimizer.params]
    if decoder_std is not None:
        assert not grads[-1].any()  # a fixed log_std gets no update
        params, grads = params[:-1], grads[:-1]
    n_enc, n_dec = len(vae.encoder.params), len(vae.decoder.params)
    zt = torch.tensor(z)
    stats = _torch_mlp(zt, params[:n_enc], activation)
    mu, logvar = stats[:, :2], stats[:, 2:].clamp(-12, 8)
    recon = _torch_mlp(mu + torch.exp(0.5 * logvar) * torch.tensor(eps), params[n_enc : n_enc + n_dec], activation)
    log_std = params[-1] if decoder_std is None else torch.tensor(vae.log_std)
    nll = 0.5 * (((zt - recon) / torch.exp(log_std)) ** 2).sum(1) + log_std.sum() + 1.5 * math.log(2 * math.pi)
    kl = 0.5 * (mu**2 + torch.exp(logvar) - 1 - logvar).sum(1)
    expected = (nll + kl).mean()
    expected.backward()
    assert loss == pytest.approx(float(expected.detach()), rel=1e-12)
    assert len(grads) == len(params)
    for g, p in zip(grads, params):
        assert p.grad is not None
        np.testing.assert_allclose(g, p.grad.numpy(), rtol=1e-9, atol=1e-12)


def test_adam_matches_torch() -> None:
    rng = np.random.default_rng(0)
    w, b = rng.normal(size=(3, 2)), rng.normal(size=2)
    wt, bt = torch.tensor(w, requires_grad=True), torch.tensor(b, requires_grad=True)
    ours = Adam([w, b], lr=0.01)
    theirs = torch.optim.Adam([wt, bt], lr=0.01)
    for _ in range(5):
        gw, gb = rng.normal(size=(3, 2)), rng.normal(size=2)
        ours.step([gw, gb])
        wt.grad, bt.grad = torch.tensor(gw), torch.tensor(gb)
        theirs.step()
    np.testing.assert_allclose(ours.params[0], wt.detach().numpy(), rtol=1e-10)
    np.testing.assert_allclose(ours.params[1], bt.detach().numpy(), rtol=1e-10)


def test_numpy_mlp_init_bounds_match_torch_linear() -> None:
    net = NumpyMLP([4, 16, 1], "relu", np.random.default_rng(0))
    assert np.abs(net.params[0]).max() <= 0.5  # 1 / sqrt(fan_in = 4)
    assert np.abs(net.params[2]).max() <= 0.25  # 1 / sqrt(16)


def test_neg_elbo_is_the_formula_at_the_posterior_mean() -> None:
    vae = VAEDensity(2, seed=0)
    z = np.array([[0.1, -0.2], [0.5, 0.5]])
    stats = vae.encoder(z)
    mu, logvar = stats[:, :2], np.clip(stats[:, 2:], -12, 8)
    recon = vae.decoder(mu)
    sigma = 0.05
    nll = 0.5 * (((z - recon) / sigma) ** 2).sum(1) + 2 * math.log(sigma) + math.log(2 * math.pi)
    kl = 0.5 * (mu**2 + np.exp(logvar) - 1 - logvar).sum(1)
    np.testing.assert_allclose(vae.neg_elbo(z), nll + kl, rtol=1e-12)


def test_fit_learns_the_density_rare_latents_score_higher() -> None:
    rng = np.random.default_rng(0)
    z = rng.normal(0.0, 0.2, size=(2048, 2))
    vae = VAEDensity(2, seed=0)
    first = vae.fit(z)
    for _ in range(15):
        last = vae.fit(z)
    assert vae.n_fits == 16
    assert last < first
    common, rare = vae.neg_elbo(np.array([[0.0, 0.0], [1.0, -1.0]]))
    assert rare > common + 10


def test_importance_weighted_bound_is_tighter_than_the_elbo() -> None:
    rng = np.random.default_rng(0)
    z = rng.normal(0.0, 0.2, size=(1024, 2))
    vae = VAEDensity(2, seed=0)
    for _ in range(10):
        vae.fit(z)
    test = z[:200]
    single = VAEDensity.from_state_dict({**vae.state_dict(), "config": {**vae.config, "n_samples": 1}})
    many = VAEDensity.from_state_dict({**vae.state_dict(), "config": {**vae.config, "n_samples": 64}})
    # -IWAE_k <= -ELBO in expectation; averaged over 200 latents the gap is clear.
    assert many.neg_elbo(test).mean() < single.neg_elbo(test).mean()


def test_state_round_trip_continues_identically(tmp_path: object) -> None:
    rng = np.random.default_rng(0)
    z = rng.normal(size=(300, 2))
    a = VAEDensity(2, seed=1, n_samples=2)
    a.fit(z)
    save_state("vae.pt", "vae", 1, {"vae": a.state_dict()})
    b = VAEDensity.from_state_dict(load_state("vae.pt", "vae", (1,))["vae"])
    assert repr(a) == repr(b)
    assert a.fit(z) == b.fit(z)  # same weights, optimizer and generator state
    np.testing.assert_array_equal(a.neg_elbo(z), b.neg_elbo(z))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"input_dim": 0}, "input_dim"),
        ({"input_dim": 2, "latent_dim": 0}, "latent_dim"),
        ({"input_dim": 2, "decoder_std": -1.0}, "decoder_std"),
        ({"input_dim": 2, "activation": "gelu"}, "activation"),
        ({"input_dim": 2, "n_samples": -1}, "n_samples"),
        ({"input_dim": 2, "lr": 0.0}, "lr"),
    ],
)
def test_bad_arguments_name_the_parameter(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        VAEDensity(**kwargs)


def test_bad_latents_are_refused() -> None:
    vae = VAEDensity(2)
    with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
        vae.neg_elbo(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="NaN or inf"):
        vae.fit(np.array([[0.0, np.inf]]))
    with pytest.raises(ValueError, match="empty"):
        vae.fit(np.zeros((0, 2)))


def test_single_blas_thread_limits_blas_and_restores_it() -> None:
    from tests_support import blas_threads

    from sb3_latent_bonus.numpy_nn import single_blas_thread

    before = blas_threads()
    assert before
    with single_blas_thread():
        assert blas_threads() == [1] * len(before)
    assert blas_threads() == before


def test_one_blas_thread_gives_the_same_fit_and_scores_bit_for_bit() -> None:
    from sb3_latent_bonus.numpy_nn import single_blas_thread

    z = np.random.default_rng(0).standard_normal((3000, 6))  # products large enough to thread
    runs = []
    for limit in (False, True):
        vae = VAEDensity(input_dim=6, seed=3)
        if limit:
            with single_blas_thread():
                vae.fit(z, epochs=2)
                scores = vae.score(z)
        else:
            vae.fit(z, epochs=2)
            scores = vae.score(z)
        runs.append((scores, np.concatenate([p.ravel() for p in vae.optimizer.params])))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])

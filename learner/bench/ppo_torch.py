"""PyTorch reference for the PPO update benchmark (run by `cargo run -p hover-learner --example ppo_throughput`).

The same update as hover_learner::PpoLearner::update, written the way rsl_rl writes it: GAE with truncation
bootstrap, advantage normalisation, 5 epochs x 4 shuffled minibatches, clipped surrogate, clipped value loss,
entropy bonus, adaptive-KL learning rate, global gradient clipping, Adam, then the observation normalisers
absorb the batch. Prints one JSON line with the measured throughput.
"""

import argparse
import json
import math
import time

import torch
from torch import nn


def mlp(sizes):
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ELU())
    return nn.Sequential(*layers)


class Normalizer:
    def __init__(self, size, device, clip=5.0, eps=1e-8):
        self.mean = torch.zeros(size, device=device, dtype=torch.float64)
        self.var = torch.ones(size, device=device, dtype=torch.float64)
        self.count = 0.0
        self.clip, self.eps = clip, eps

    def __call__(self, x):
        return ((x - self.mean.float()) / torch.sqrt(self.var.float() + self.eps)).clamp(-self.clip, self.clip)

    def update(self, x):
        x = x.double()
        n = x.shape[0]
        batch_mean, batch_var = x.mean(0), x.var(0, unbiased=False)
        total = self.count + n
        delta = batch_mean - self.mean
        m2 = self.var * self.count + batch_var * n + delta.square() * self.count * n / total
        self.mean = self.mean + delta * n / total
        self.var = m2 / total
        self.count = total


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--envs", type=int, default=256)
    parser.add_argument("--steps", type=int, default=24)
    parser.add_argument("--obs", type=int, default=913)
    parser.add_argument("--critic-obs", type=int, default=1000)
    parser.add_argument("--actions", type=int, default=19)
    parser.add_argument("--iterations", type=int, default=2)
    parser.add_argument("--threads", type=int, default=0)
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args()
    if args.threads > 0:
        torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    device = torch.device(args.device)
    hidden = [512, 256, 128]
    actor = mlp([args.obs] + hidden + [args.actions]).to(device)
    critic = mlp([args.critic_obs] + hidden + [1]).to(device)
    log_std = nn.Parameter(torch.zeros(args.actions, device=device))
    params = list(actor.parameters()) + list(critic.parameters()) + [log_std]
    lr = 1e-3
    optimizer = torch.optim.Adam(params, lr=lr)
    actor_norm, critic_norm = Normalizer(args.obs, device), Normalizer(args.critic_obs, device)
    gamma, lam, clip, epochs, minibatches = 0.99, 0.95, 0.2, 5, 4
    entropy_coef, value_coef, max_grad_norm, desired_kl = 0.005, 1.0, 0.2, 0.01

    T, N, A = args.steps, args.envs, args.actions
    obs = torch.rand(T, N, args.obs, device=device) * 5 - 2
    critic_obs = torch.rand(T, N, args.critic_obs, device=device) * 2 - 1
    with torch.no_grad():
        mu = actor(actor_norm(obs))
        std = log_std.exp().expand_as(mu)
        actions = mu + std * torch.randn_like(mu)
        dist = torch.distributions.Normal(mu, std)
        old_log_probs = dist.log_prob(actions).sum(-1)
        values = critic(critic_norm(critic_obs)).squeeze(-1)
    rewards = -actions.square().sum(-1)
    terminated = torch.rand(T, N, device=device) < 0.1
    truncated = torch.rand(T, N, device=device) < 0.1
    final_values = values.clone()
    last_values = values[-1].clone()

    def update():
        nonlocal lr
        # GAE (rsl_rl): truncation adds gamma * V(final) to the reward, then the episode boundary stops it.
        trunc = truncated & ~terminated
        r = rewards + gamma * final_values * trunc
        dones = (terminated | trunc).float()
        advantages = torch.zeros_like(values)
        next_adv = torch.zeros(N, device=device)
        next_value = last_values
        for t in reversed(range(T)):
            cont = 1.0 - dones[t]
            delta = r[t] + gamma * cont * next_value - values[t]
            next_adv = delta + gamma * lam * cont * next_adv
            advantages[t] = next_adv
            next_value = values[t]
        returns = advantages + values
        adv = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        flat = lambda x, w=None: x.reshape(T * N, -1) if w else x.reshape(T * N)
        b_obs, b_cobs, b_act = flat(obs, 1), flat(critic_obs, 1), flat(actions, 1)
        b_mu, b_std = flat(mu, 1), flat(std, 1)
        b_logp, b_val, b_ret, b_adv = flat(old_log_probs), flat(values), flat(returns), flat(adv)
        size = T * N // minibatches
        for _ in range(epochs):
            perm = torch.randperm(T * N, device=device)
            for k in range(minibatches):
                idx = perm[k * size:(k + 1) * size]
                m = actor(actor_norm(b_obs[idx]))
                s = log_std.exp().expand_as(m)
                with torch.no_grad():
                    kl = torch.sum(torch.log(s / b_std[idx] + 1e-5)
                                   + (b_std[idx].square() + (b_mu[idx] - m).square()) / (2.0 * s.square()) - 0.5,
                                   dim=-1).mean()
                    kl_value = kl.item()
                    if kl_value > desired_kl * 2.0:
                        lr = max(1e-5, lr / 1.5)
                    elif 0.0 < kl_value < desired_kl / 2.0:
                        lr = min(1e-2, lr * 1.5)
                    for group in optimizer.param_groups:
                        group["lr"] = lr
                logp = (-0.5 * ((b_act[idx] - m) / s).square() - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
                entropy = (log_std + 0.5 + 0.5 * math.log(2 * math.pi)).sum()
                ratio = torch.exp(logp - b_logp[idx])
                surrogate = torch.max(-b_adv[idx] * ratio, -b_adv[idx] * ratio.clamp(1 - clip, 1 + clip)).mean()
                v = critic(critic_norm(b_cobs[idx])).squeeze(-1)
                v_clipped = b_val[idx] + (v - b_val[idx]).clamp(-clip, clip)
                value_loss = torch.max((v - b_ret[idx]).square(), (v_clipped - b_ret[idx]).square()).mean()
                loss = surrogate + value_coef * value_loss - entropy_coef * entropy
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(params, max_grad_norm)
                optimizer.step()
                loss.item()
        actor_norm.update(b_obs)
        critic_norm.update(b_cobs)

    update()  # warm-up
    if device.type == "cuda":
        torch.cuda.synchronize()
    start = time.perf_counter()
    for _ in range(args.iterations):
        update()
    if device.type == "cuda":
        torch.cuda.synchronize()
    elapsed = time.perf_counter() - start
    samples = T * N * args.iterations
    print(json.dumps({
        "samples_per_second": samples / elapsed,
        "seconds_per_update": elapsed / args.iterations,
        "threads": torch.get_num_threads(),
        "torch": torch.__version__,
    }))


if __name__ == "__main__":
    main()

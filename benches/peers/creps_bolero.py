#!/usr/bin/env python3
"""Same-work comparison: the reference C-REPS against `handover train --synthetic`.

Problem (src/synthetic.rs): R(w, s) = -|w - M s - b|^2, s ~ U[-1, 1]^2, w in d dims,
M_ij ~ N(0, 1), b_i ~ N(0, 0.25); policy starts at N(0, I) with affine features [1, s].
M, b and the 100 test contexts are rebuilt here bit for bit from the seed with the
project's generator (splitmix64 + Box-Muller, src/rng.rs), and checked against the
initial reward the Rust binary prints. Score: roll-outs until the mean policy's average
test reward reaches 1 % of its initial value (checked after every update), and the
median wall time of one update.

Reference learner:
  * rock-learning/bolero's `CREPSOptimizer` if it is importable (it is not on PyPI: the
    PyPI package named "bolero" is an unrelated genomics project; install bolero from
    https://github.com/rock-learning/bolero to use it), with its defaults
    (epsilon 2, min_eta 1e-8, 100 samples per update, a new update every 25 roll-outs,
    gamma 1e-4, affine features);
  * otherwise the same reference formulation written here with numpy/scipy from the
    equations of the spec (§1) and those defaults, labelled "reference (numpy/scipy)":
    dual minimised with L-BFGS-B and numerical gradients from (1, 1, ...), weights
    softmax((R - theta^T phi) / eta), covariance of the residuals around the previous mean
    with Z = ((sum d)^2 - sum d^2) / sum d, mean by ridge regression (gamma 1e-4).

Usage: python3 benches/peers/creps_bolero.py [--seeds 10] [--handover target/release/handover]
"""

import argparse
import math
import re
import subprocess
import sys
import time

import numpy as np
from scipy.optimize import fmin_l_bfgs_b

MASK = (1 << 64) - 1
TEST_CONTEXTS = 100
MARK = 0.01


class Rng:
    """splitmix64 with Box-Muller, as src/rng.rs."""

    def __init__(self, seed):
        self.state = (seed ^ 0x9E3779B97F4A7C15) & MASK

    def next_u64(self):
        self.state = (self.state + 0x9E3779B97F4A7C15) & MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        return z ^ (z >> 31)

    def uniform(self):
        return (self.next_u64() >> 11) / float(1 << 53)

    def normal(self):
        u1 = max(self.uniform(), 1e-300)
        u2 = self.uniform()
        return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


def problem(dim, seed):
    rng = Rng(seed)
    m = np.array([[rng.normal() for _ in range(2)] for _ in range(dim)])
    b = np.array([0.5 * rng.normal() for _ in range(dim)])
    test = np.array([[2.0 * rng.uniform() - 1.0, 2.0 * rng.uniform() - 1.0]
                     for _ in range(TEST_CONTEXTS)])
    return m, b, test


def reward(m, b, w, s):
    r = w - m.dot(s) - b
    return -float(r.dot(r))


def test_reward(m, b, test, mean_of):
    return float(np.mean([reward(m, b, mean_of(s), s) for s in test]))


class ReferenceCreps:
    """The reference formulation (spec §1) with the reference implementation's defaults."""

    def __init__(self, dim, seed, epsilon=2.0, min_eta=1e-8, n_samples=100,
                 train_freq=25, gamma=1e-4):
        self.rng = np.random.RandomState(seed)
        self.eps, self.min_eta, self.gamma = epsilon, min_eta, gamma
        self.n_samples, self.train_freq = n_samples, train_freq
        self.W = np.zeros((dim, 3))
        self.Sigma = np.eye(dim)
        self.phis, self.ws, self.rs = [], [], []
        self.count = 0
        self.update_times = []

    @staticmethod
    def features(s):
        return np.array([1.0, s[0], s[1]])

    def mean(self, s):
        return self.W.dot(self.features(s))

    def sample(self, s):
        return self.rng.multivariate_normal(self.mean(s), self.Sigma)

    def feedback(self, s, w, r):
        self.phis.append(self.features(s))
        self.ws.append(w)
        self.rs.append(r)
        del self.phis[:-self.n_samples], self.ws[:-self.n_samples], self.rs[:-self.n_samples]
        self.count += 1
        if self.count % self.train_freq:
            return False
        t0 = time.perf_counter()
        self._update(np.array(self.phis), np.array(self.ws), np.array(self.rs))
        self.update_times.append(time.perf_counter() - t0)
        return True

    def _update(self, phi, w, r):
        n = len(r)
        phi_bar = phi.mean(axis=0)

        def dual(x):
            eta, theta = x[0], x[1:]
            a = (r - phi.dot(theta)) / eta
            mx = a.max()
            return eta * self.eps + theta.dot(phi_bar) + eta * (mx + math.log(np.exp(a - mx).sum() / n))

        bounds = [(self.min_eta, None)] + [(None, None)] * phi.shape[1]
        x, _, _ = fmin_l_bfgs_b(dual, np.ones(1 + phi.shape[1]), approx_grad=True, bounds=bounds)
        eta, theta = x[0], x[1:]
        logd = (r - phi.dot(theta)) / eta
        d = np.exp(logd - logd.max())
        d /= d.sum()
        d[d == 0] = np.finfo(float).eps
        z = (d.sum() ** 2 - (d ** 2).sum()) / d.sum()
        resid = w - phi.dot(self.W.T)
        self.Sigma = (resid * d[:, None]).T.dot(resid) / z
        a = phi.T.dot(phi * d[:, None]) + self.gamma * np.eye(phi.shape[1])
        self.W = np.linalg.pinv(a).dot(phi.T).dot(w * d[:, None]).T


class BoleroCreps:
    """rock-learning/bolero's CREPSOptimizer with its defaults."""

    def __init__(self, dim, seed):
        from bolero.optimizer import CREPSOptimizer  # noqa: F401 (checked by available())
        self.opt = CREPSOptimizer(initial_params=np.zeros(dim), variance=1.0,
                                  context_features="affine", random_state=seed)
        self.opt.init(dim, 2)
        self.dim = dim
        self.count = 0
        self.update_times = []

    def mean(self, s):
        return self.opt.best_policy()(np.asarray(s), explore=False)

    def sample(self, s):
        self.opt.set_context(np.asarray(s))
        p = np.empty(self.dim)
        self.opt.get_next_parameters(p)
        return p

    def feedback(self, s, w, r):
        self.count += 1
        t0 = time.perf_counter()
        self.opt.set_evaluation_feedback([r])
        if self.count % self.opt.train_freq == 0:
            self.update_times.append(time.perf_counter() - t0)
            return True
        return False

    @staticmethod
    def available():
        try:
            from bolero.optimizer import CREPSOptimizer  # noqa: F401
            return True
        except Exception:
            return False


def run_reference(make, dim, seed, max_rollouts=10000):
    m, b, test = problem(dim, seed)
    learner = make(dim, seed)
    initial = test_reward(m, b, test, learner.mean)
    ctx = np.random.RandomState(seed + 1000)
    for n in range(1, max_rollouts + 1):
        s = ctx.uniform(-1.0, 1.0, 2)
        w = learner.sample(s)
        if learner.feedback(s, w, reward(m, b, w, s)):
            if test_reward(m, b, test, learner.mean) >= MARK * initial:
                return n, initial, learner.update_times
    return None, initial, learner.update_times


def run_ours(exe, dim, seed):
    out = subprocess.run([exe, "train", "--synthetic", "--dim", str(dim), "--seed", str(seed)],
                         capture_output=True, text=True)
    line = out.stdout.strip()
    mk = re.search(r"rollouts_to_mark=(\d+)", line)
    init = float(re.search(r"initial_reward=(-?[0-9.]+)", line).group(1))
    us = float(re.search(r"median_update_us=([0-9.]+)", line).group(1))
    return (int(mk.group(1)) if mk else None), init, us


def median(v):
    v = sorted(v)
    return v[len(v) // 2] if v else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--handover", default="target/release/handover")
    args = ap.parse_args()
    if BoleroCreps.available():
        ref_name, ref_make = "bolero CREPSOptimizer", BoleroCreps
    else:
        ref_name, ref_make = "reference (numpy/scipy)", ReferenceCreps
        print("note: rock-learning/bolero is not importable (PyPI 'bolero' is another project);"
              " using the reference formulation written with numpy/scipy", file=sys.stderr)
    runs = [(3, ref_name + ", defaults", ref_make),
            (10, ref_name + ", defaults", ref_make)]
    if ref_make is ReferenceCreps:
        runs.append((10, "reference (numpy/scipy), hand-tuned eps 1, 200 samples",
                     lambda d, s: ReferenceCreps(d, s, epsilon=1.0, n_samples=200)))
    ours_cache = {}
    for dim, name, make in runs:
        print(f"\n== d = {dim}: {name} vs handover train --synthetic (defaults) ==")
        print(f"{'seed':>4} {'initial R':>10} {'reference':>10} {'ours':>6}")
        ref_n, our_n, ref_t, our_t = [], [], [], []
        for seed in range(args.seeds):
            n_ref, init, times = run_reference(make, dim, seed)
            if (dim, seed) not in ours_cache:
                ours_cache[(dim, seed)] = run_ours(args.handover, dim, seed)
            n_our, init_rust, us = ours_cache[(dim, seed)]
            if abs(init - init_rust) > 1e-3 * max(1.0, abs(init)):
                sys.exit(f"problem mismatch d={dim} seed={seed}: {init} vs {init_rust}")
            ref_n.append(n_ref)
            our_n.append(n_our)
            ref_t.extend(times)
            our_t.append(us)
            print(f"{seed:>4} {init:>10.4f} {str(n_ref or '-'):>10} {str(n_our or '-'):>6}")
        ok_ref = [n for n in ref_n if n]
        ok_our = [n for n in our_n if n]
        print(f"reached the 1 % mark: reference {len(ok_ref)}/{args.seeds} "
              f"(median {median(ok_ref)} roll-outs), ours {len(ok_our)}/{args.seeds} "
              f"(median {median(ok_our)} roll-outs)")
        tr, to = median(ref_t) * 1e6, median(our_t)
        print(f"median update time: reference {tr:.0f} us, ours {to:.1f} us "
              f"({tr / to:.0f}x faster)")


if __name__ == "__main__":
    main()

"""Benchmark of the Gymnasium envs: env steps per second at a 20 Hz control rate on Scenario 1's
plant (dt = 1 ms: 50 RK4 steps of the plant per env step), random actions, in one run:

* the single env (``gymnasium.make``), N = 1;
* ``gymnasium.vector.SyncVectorEnv`` over N single envs, N in {1, 16, 64};
* the native vector env (``vectorization_mode="vector_entry_point"``: N loops stepped in C++ on
  threads, GIL released, their plants in SIMD lanes), N in {1, 16, 64}, and at N = 64 the same
  with the lanes off (``batch=False``: one loop at a time on each thread).

Targets on the project's 2-core machine: native >= 10x SyncVectorEnv at N = 64, and >= 100,000
env steps per second. ``--dt`` changes the plant's RK4 step (the physics cost per env step is
proportional to control_period / dt).

    python benchmarks/gym.py [--seconds 3] [--dt 0.001] [--rounds 3]

``--seconds`` per configuration, split over ``--rounds`` alternating rounds (best round kept).
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium
import numpy as np

import auvfunnel as af
import auvfunnel.gym as ag


def rate(env, n: int, seconds: float) -> float:
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    shape = (n, 6) if n > 1 or hasattr(env, "num_envs") else (6,)
    steps = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(20):
            obs, reward, terminated, truncated, _ = env.step(rng.uniform(-0.2, 0.2, shape))
            if not hasattr(env, "num_envs") and (terminated or truncated):
                env.reset()
        steps += 20 * n
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--dt", type=float, default=0.001)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    scenario = af.paper_scenario(1)
    scenario.dt = args.dt
    kwargs = dict(scenario=scenario, control_period=0.05)
    print(
        f"20 Hz control, dt = {args.dt * 1e3:g} ms ({round(0.05 / args.dt)} plant RK4 steps per "
        f"env step), {os.cpu_count()} cores, random actions, lanes: "
        f"{af._core.batch_lane_width()} ({af._core.batch_simd_target()})"
    )
    single_env = gymnasium.make(ag.ENV_ID, **kwargs)
    single = max(rate(single_env, 1, args.seconds / args.rounds) for _ in range(args.rounds))
    print(f"  single env:            {single:10.0f} env steps/s")
    # The configurations alternate in rounds and each keeps its best round: the host's clock and
    # core share drift over seconds, and this keeps a slow moment from landing on one of them.
    results = {}
    for n in (1, 16, 64):
        envs = {
            "sync": gymnasium.vector.SyncVectorEnv(
                [lambda: gymnasium.make(ag.ENV_ID, **kwargs)] * n
            ),
            "native": gymnasium.make_vec(
                ag.ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **kwargs
            ),
        }
        if n == 64:
            envs["lanes off"] = gymnasium.make_vec(
                ag.ENV_ID,
                num_envs=n,
                vectorization_mode="vector_entry_point",
                batch=False,
                **kwargs,
            )
        best = dict.fromkeys(envs, 0.0)
        for _ in range(args.rounds):
            for name, env in envs.items():
                best[name] = max(best[name], rate(env, n, args.seconds / args.rounds))
        results[n] = best
        print(
            f"  N = {n:2d}: SyncVectorEnv {best['sync']:10.0f}   native {best['native']:10.0f} "
            f"env steps/s   ratio {best['native'] / best['sync']:5.1f}x"
        )
    lanes_off = results[64]["lanes off"]
    print(
        f"  N = 64, lanes off (batch=False): native {lanes_off:10.0f} env steps/s; the lanes "
        f"give {results[64]['native'] / lanes_off:.2f}x"
    )
    results = {n: (r["sync"], r["native"]) for n, r in results.items()}
    sync64, native64 = results[64]
    print(
        f"native / SyncVectorEnv at N = 64: {native64 / sync64:.1f}x (target >= 10x: "
        f"{'met' if native64 / sync64 >= 10 else 'NOT met'}); native at N = 64: "
        f"{native64:.0f} env steps/s (target >= 100,000: "
        f"{'met' if native64 >= 1e5 else 'NOT met'})"
    )
    per_step = 1e6 / native64 * min(os.cpu_count() or 1, 64)
    print(
        f"  native cost per env step and core: {per_step:.1f} us "
        f"({per_step / round(0.05 / args.dt):.2f} us per plant RK4 step)"
    )


if __name__ == "__main__":
    main()

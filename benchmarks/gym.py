"""Benchmark of the Gymnasium envs: env steps per second at a 20 Hz control rate on Scenario 1's
plant (dt = 1 ms: 50 RK4 steps of the plant per env step), random actions, in one run:

* the single env (``gymnasium.make``), N = 1;
* ``gymnasium.vector.SyncVectorEnv`` over N single envs, N in {1, 16, 64};
* the native vector env (``vectorization_mode="vector_entry_point"``: N loops stepped in C++ on
  threads, GIL released), N in {1, 16, 64}.

Targets on the project's 2-core machine: native >= 10x SyncVectorEnv at N = 64, and >= 100,000
env steps per second. ``--dt`` changes the plant's RK4 step (the physics cost per env step is
proportional to control_period / dt).

    python benchmarks/gym.py [--seconds 3] [--dt 0.001]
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
    args = parser.parse_args()
    scenario = af.paper_scenario(1)
    scenario.dt = args.dt
    kwargs = dict(scenario=scenario, control_period=0.05)
    print(
        f"20 Hz control, dt = {args.dt * 1e3:g} ms ({round(0.05 / args.dt)} plant RK4 steps per "
        f"env step), {os.cpu_count()} cores, random actions"
    )
    single = rate(gymnasium.make(ag.ENV_ID, **kwargs), 1, args.seconds)
    print(f"  single env:            {single:10.0f} env steps/s")
    results = {}
    for n in (1, 16, 64):
        sync = gymnasium.vector.SyncVectorEnv([lambda: gymnasium.make(ag.ENV_ID, **kwargs)] * n)
        native = gymnasium.make_vec(
            ag.ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **kwargs
        )
        results[n] = (rate(sync, n, args.seconds), rate(native, n, args.seconds))
        print(
            f"  N = {n:2d}: SyncVectorEnv {results[n][0]:10.0f}   native {results[n][1]:10.0f} "
            f"env steps/s   ratio {results[n][1] / results[n][0]:5.1f}x"
        )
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

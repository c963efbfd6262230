"""Train a PPO agent (Stable-Baselines3) on the native vector env and score it against the
built-in controllers' reference returns on the same env and seeds.

    pip install ".[rl]" stable-baselines3
    python examples/train_ppo.py                      # 4M env steps, about 5 min on 2 cores
    python examples/train_ppo.py --timesteps 1000000  # about 1.5 min

Not run in CI (it needs torch). The agent acts every 50 ms (20 Hz) on Scenario 1's plant; its
score is the mean return of deterministic episodes on the evaluation seeds.
"""

from __future__ import annotations

import argparse
import time

import gymnasium
import numpy as np

import auvfunnel as af
import auvfunnel.gym as ag


class SB3VecEnv:
    """Stable-Baselines3's VecEnv interface over auvfunnel's native vector env."""

    def __new__(cls, venv):
        from stable_baselines3.common.vec_env.base_vec_env import VecEnv

        class Adapter(VecEnv):
            def __init__(self, venv):
                self.venv = venv
                super().__init__(
                    venv.num_envs, venv.single_observation_space, venv.single_action_space
                )
                self._actions = None
                self._episode_returns = np.zeros(venv.num_envs)
                self._episode_lengths = np.zeros(venv.num_envs, dtype=int)

            def reset(self):
                obs, _ = self.venv.reset(seed=int(np.random.SeedSequence().entropy % 2**31))
                self._episode_returns[:] = 0.0
                self._episode_lengths[:] = 0
                return obs

            def step_async(self, actions):
                self._actions = actions

            def step_wait(self):
                # SAME_STEP autoreset: an ended env's next observation is already its reset one
                obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
                done = terminated | truncated
                self._episode_returns += rewards
                self._episode_lengths += 1
                infos = [{} for _ in range(self.num_envs)]
                for i in np.flatnonzero(done):
                    infos[i] = {
                        "terminal_observation": info["final_obs"][i],
                        "TimeLimit.truncated": bool(truncated[i] and not terminated[i]),
                        "episode": {
                            "r": float(self._episode_returns[i]),
                            "l": int(self._episode_lengths[i]),
                        },
                    }
                    self._episode_returns[i] = 0.0
                    self._episode_lengths[i] = 0
                return obs, rewards.astype(np.float32), done, infos

            def close(self):
                self.venv.close()

            def get_attr(self, name, indices=None):
                return [getattr(self.venv, name)] * self.num_envs

            def set_attr(self, name, value, indices=None):
                setattr(self.venv, name, value)

            def env_method(self, name, *args, indices=None, **kwargs):
                return [getattr(self.venv, name)(*args, **kwargs)]

            def env_is_wrapped(self, wrapper_class, indices=None):
                return [False] * self.num_envs

        return Adapter(venv)


def evaluate(model, seeds, duration) -> tuple[list[float], list[str]]:
    """Returns and how each episode ended (truncated at the end, or terminated at t)."""
    scenario = af.paper_scenario(1)
    scenario.duration = duration
    returns, endings = [], []
    for seed in seeds:
        env = ag.FunnelTrackingEnv(scenario)
        obs, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += reward
            done = terminated or truncated
        returns.append(total)
        loop = env.unwrapped.loop
        endings.append(
            f"kept the funnel to the end ({loop.time:g} s)"
            if truncated and not terminated
            else f"terminated at t = {loop.time:g} s (a funnel breach)"
            if loop.first_breach_time >= 0.0
            else f"terminated at t = {loop.time:g} s ({loop.status.message})"
        )
    return returns, endings


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=4_000_000)
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--duration", type=float, default=100.0, help="episode length [s]")
    parser.add_argument("--learning-rate", type=float, default=3e-4)
    parser.add_argument("--gamma", type=float, default=0.995)
    parser.add_argument("--n-steps", type=int, default=256, help="rollout steps per env")
    parser.add_argument(
        "--log-std-init",
        type=float,
        default=-2.0,
        help="initial log std of the Gaussian policy (0: std 1, the whole action box, which "
        "breaches the funnel at once; -2: std 0.14)",
    )
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    from stable_baselines3 import PPO

    scenario = af.paper_scenario(1)
    scenario.duration = args.duration
    randomization = ag.Randomization(initial_pose_fraction=0.5)
    venv = gymnasium.make_vec(
        ag.ENV_ID,
        num_envs=args.envs,
        vectorization_mode="vector_entry_point",
        scenario=scenario,
        randomization=randomization,
        autoreset_mode=gymnasium.vector.AutoresetMode.SAME_STEP,
    )
    model = PPO(
        "MlpPolicy",
        SB3VecEnv(venv),
        n_steps=args.n_steps,
        batch_size=1024,
        learning_rate=args.learning_rate,
        gamma=args.gamma,
        policy_kwargs=dict(log_std_init=args.log_std_init),
        verbose=0,
        seed=args.seed,
    )
    start = time.perf_counter()
    model.learn(total_timesteps=args.timesteps)
    elapsed = time.perf_counter() - start
    seeds = (0, 1, 2)
    score, endings = evaluate(model, seeds, args.duration)
    reference = ag.reference_returns(seeds=seeds, scenario=scenario)
    print(
        f"PPO: {args.timesteps} env steps on {args.envs} envs in {elapsed:.0f} s "
        f"({args.timesteps / elapsed:.0f} steps/s including the updates); learning rate "
        f"{args.learning_rate:g}, gamma {args.gamma:g}, n_steps {args.n_steps}, log std init "
        f"{args.log_std_init:g}, seed {args.seed}"
    )
    print(
        f"  PPO      mean return {np.mean(score):9.2f}   per seed "
        + " ".join(f"{v:.2f}" for v in score)
    )
    for seed, ending in zip(seeds, endings):
        print(f"    seed {seed}: {ending}")
    for name, values in reference.items():
        print(f"  {name:8s} mean return {np.mean(values):9.2f}")


if __name__ == "__main__":
    main()

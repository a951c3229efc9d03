"""rsl-rl integration: VecEnv adapter, models, PPO extensions and logging."""

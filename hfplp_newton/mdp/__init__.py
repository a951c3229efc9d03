"""MDP terms: observations, rewards, terminations, resets, commands, curriculum and randomization."""

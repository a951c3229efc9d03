"""Evaluation of trained policies: metrics, rollouts and the paper's experiments (tools/eval.py)."""

"""The env's observation groups, assembled from the terms of :mod:`hfplp_newton.mdp.observations`.

``policy`` is the noisy history of o_t (``history_length`` frames, oldest first), ``critic`` the noise-free o_t
followed by the privileged terms, ``labels`` the disturbance observer's targets (SI units, unscaled) and
``proprio`` the noise-free o_t. Each term is scaled by ``ObsCfg.scales``; the policy frame adds uniform noise of
``ObsCfg.noise`` (in the term's units) times that scale; every group but the labels is clipped to ``ObsCfg.clip``.
The history itself is the env's state: :meth:`ObservationGroups.compute` takes it and returns the next one.
"""

from __future__ import annotations

import torch

from ..config import ConfigError, ObsCfg
from .observations import OBSERVATION_TERMS

__all__ = ["ObservationGroups", "resolve_terms"]


def resolve_terms(names, registry: dict, key: str) -> list:
    """The functions of ``registry`` named by ``names``; raises ConfigError naming ``key`` and the unknown ones."""
    unknown = [n for n in names if n not in registry]
    if unknown:
        raise ConfigError(f"{key}: unknown term(s) {unknown}; available: {sorted(registry)}")
    return [registry[n] for n in names]


class ObservationGroups:
    """The terms, scales and noise of each group, checked against the config once.

    Args:
        cfg: The env's observation config.
        device: The env's torch device.
        generator: The env's generator; the policy frame's noise draws from it.
    """

    def __init__(self, cfg: ObsCfg, device: torch.device, generator: torch.Generator):
        self.cfg = cfg
        self.device = device
        self.generator = generator
        self._labels = resolve_terms(cfg.labels, OBSERVATION_TERMS, "env.observations.labels")
        self._groups = {
            group: (resolve_terms(names, OBSERVATION_TERMS, f"env.observations.{group}"), names)
            for group, names in (("policy", cfg.policy), ("privileged", cfg.privileged))
        }
        for key in ("scales", "noise"):
            unknown = sorted(set(getattr(cfg, key)) - set(OBSERVATION_TERMS))
            if unknown:
                raise ConfigError(f"env.observations.{key}: unknown term(s) {unknown}; available: {sorted(OBSERVATION_TERMS)}")
        if cfg.history_length < 1:
            raise ConfigError(f"env.observations.history_length must be at least 1, got {cfg.history_length}")
        self._scale: dict[str, torch.Tensor] = {}
        self._noise: dict[str, torch.Tensor] = {}
        self._policy_columns: dict[str, slice] | None = None

    def policy_columns(self, env) -> dict[str, slice]:
        """Term -> its columns in one policy frame (the :meth:`layout` of ``"policy"``, read once)."""
        if self._policy_columns is None:
            self._policy_columns = {n: slice(start, start + width) for n, start, width in self.layout(env)}
        return self._policy_columns

    def newest_frame_term(self, env, history: torch.Tensor, name: str) -> torch.Tensor:
        """Term ``name`` (envs, width) as the newest frame of the policy ``history`` holds it, noise and clip included,
        in the term's own units (the scale divided out): what the policy's next action sees of it."""
        columns = self.policy_columns(env)
        if name not in columns:
            raise ConfigError(f"the policy observation has no {name} term (env.observations.policy: {list(self.cfg.policy)})")
        return history[:, -1, columns[name]] / self.cfg.scales.get(name, 1.0)

    def layout(self, env, group: str = "policy") -> list[tuple[str, int, int]]:
        """(term, first column, width) of each term of one step of ``group`` ("policy" or "privileged"), in order."""
        if group not in self._groups:
            raise ConfigError(f"observation group {group!r} is unknown; available: {sorted(self._groups)}")
        terms, names = self._groups[group]
        layout, start = [], 0
        for name, fn in zip(names, terms):
            width = fn(env).shape[1]
            layout.append((name, start, width))
            start += width
        return layout

    def _scaled(self, env, group: str) -> torch.Tensor:
        """The terms of ``group``, concatenated and scaled (not yet clipped)."""
        terms, names = self._groups[group]
        values = [fn(env) for fn in terms]
        if group not in self._scale:
            # per-column scale and noise vectors, built once the term widths are known
            widths = torch.tensor([v.shape[1] for v in values], device=self.device)
            per_term = lambda table, default: torch.repeat_interleave(  # noqa: E731
                torch.tensor([table.get(n, default) for n in names], device=self.device), widths
            )
            self._scale[group] = per_term(self.cfg.scales, 1.0)
            self._noise[group] = per_term(self.cfg.noise, 0.0) * self._scale[group]
        return torch.cat(values, dim=1) * self._scale[group]

    def compute(self, env, history: torch.Tensor | None, reset_mask: torch.Tensor):
        """This step's groups from ``env``'s state.

        Args:
            env: The env whose terms are read.
            history: The policy frames so far, (envs, history_length, frame), or None at the first step.
            reset_mask: Envs that start an episode this step: their history is filled with the new frame.

        Returns:
            ``(groups, history, frame_noise)``: the ``policy``, ``critic``, ``labels`` and ``proprio`` groups, the
            history with the new frame, and the noise the new policy frame carries (scaled units, clipped frame
            less clean frame).
        """
        clip = self.cfg.clip
        scaled = self._scaled(env, "policy")
        u = torch.rand(scaled.shape, generator=self.generator, device=self.device)
        frame = (scaled + (2.0 * u - 1.0) * self._noise["policy"]).clamp(-clip, clip)
        clean = scaled.clamp(-clip, clip)
        if history is None:
            history = frame.unsqueeze(1).repeat(1, self.cfg.history_length, 1)
        else:
            history = torch.cat([history[:, 1:], frame.unsqueeze(1)], dim=1)
            # a fresh episode has no past: fill its history with the first observation
            fresh = frame.unsqueeze(1).expand_as(history)
            history = torch.where(reset_mask.view(-1, 1, 1), fresh, history)
        privileged = self._scaled(env, "privileged").clamp(-clip, clip)
        groups = {
            "policy": history.flatten(1),
            "critic": torch.cat([clean, privileged], dim=1),
            "labels": torch.cat([fn(env) for fn in self._labels], dim=1),
            "proprio": clean,
        }
        return groups, history, frame - clean

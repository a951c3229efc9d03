"""Classical generalized-momentum (GM) disturbance observer (paper Eq. 8, Bledt et al. 2018).

A model-based reference for the learned disturbance observer. With p = M(q) qd and the identity
M_dot = C + C^T, the momentum obeys p_dot = tau + C^T qd - G + tau_d, so the disturbance is
recovered without accelerations:

    tau_d_hat = beta p - (1 - gamma) / (1 - gamma z^-1) (beta p + tau + C^T qd - G),
    beta = (1 - gamma) / (gamma dt),  gamma = exp(-lambda dt).

M, C qd and G come from Newton's inverse dynamics; C^T qd = M_dot qd - C qd with M_dot from a
finite difference of M. On a floating base the first six components of tau_d are the world-frame
wrench at the base COM of all external forces: contacts plus F_ext.
"""

from __future__ import annotations

import math

import torch
import warp as wp

__all__ = ["GeneralizedMomentumObserver"]


class GeneralizedMomentumObserver:
    """Estimate the generalized disturbance force tau_d of every articulation of a Newton model.

    Args:
        model: The Newton model (one articulation per world, all with the same DOF count).
        dt: Sampling period [s].
        cutoff: Filter cutoff lambda [rad/s].
    """

    def __init__(self, model, dt: float, cutoff: float = 50.0):
        if dt <= 0.0 or cutoff <= 0.0:
            raise ValueError(f"dt and cutoff must be positive, got {dt} and {cutoff}")
        self.model = model
        self.num = model.articulation_count
        self.dofs = model.joint_dof_count // self.num
        if self.dofs * self.num != model.joint_dof_count or model.max_dofs_per_articulation != self.dofs:
            raise ValueError("GeneralizedMomentumObserver needs articulations that all have the same DOF count")
        self.gamma = math.exp(-cutoff * dt)
        self.beta = (1.0 - self.gamma) / (self.gamma * dt)
        self.dt = dt
        device = model.device
        self._H = wp.zeros((self.num, self.dofs, self.dofs), dtype=wp.float32, device=device)
        self._g = wp.zeros(model.joint_dof_count, dtype=wp.float32, device=device)
        self._c = wp.zeros(model.joint_dof_count, dtype=wp.float32, device=device)
        self.mass_matrix = wp.to_torch(self._H)
        self.gravity_force = wp.to_torch(self._g).view(self.num, self.dofs)
        self.coriolis_force = wp.to_torch(self._c).view(self.num, self.dofs)
        n, d = self.num, self.dofs
        dev = self.mass_matrix.device
        self._prev_mass = torch.zeros(n, d, d, dtype=torch.float64, device=dev)
        self._filtered = torch.zeros(n, d, dtype=torch.float64, device=dev)
        self._restart = torch.ones(n, dtype=torch.bool, device=dev)
        self.estimate = torch.zeros(n, d, device=dev)
        """Latest tau_d_hat, shape (articulations, dofs), in Newton's joint_f convention [N, N·m]."""

    def reset(self, mask: torch.Tensor | None = None) -> None:
        """Restart the filter of all (or the masked) articulations at the next update."""
        if mask is None:
            self._restart[:] = True
        else:
            self._restart |= mask.to(self._restart.device, torch.bool)

    def update(self, state, joint_f: torch.Tensor) -> torch.Tensor:
        """Advance one sample with the applied generalized forces ``joint_f`` (articulations, dofs)."""
        import newton

        newton.eval_inverse_dynamics_passive(
            self.model, state, mass_matrix=self._H, gravity_force=self._g, coriolis_force=self._c
        )
        qd = wp.to_torch(state.joint_qd).view(self.num, self.dofs).double()
        mass = self.mass_matrix.double()
        p = torch.einsum("nij,nj->ni", mass, qd)
        restart = self._restart.unsqueeze(-1)
        mass_rate = torch.where(restart.unsqueeze(-1), 0.0, (mass - self._prev_mass) / self.dt)
        u = self.beta * p + joint_f.double() + torch.einsum("nij,nj->ni", mass_rate, qd)
        u = u - self.coriolis_force.double() - self.gravity_force.double()
        # a restarted filter starts from tau_d_hat = 0
        self._filtered = torch.where(restart, self.beta * p, self.gamma * self._filtered + (1.0 - self.gamma) * u)
        self._prev_mass = mass.clone()
        self._restart[:] = False
        self.estimate = (self.beta * p - self._filtered).float()
        return self.estimate

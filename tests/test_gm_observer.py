"""The classical GM observer recovers a known constant external force on a floating articulation."""

import numpy as np
import torch
import warp as wp

from hfplp_newton.gm_observer import GeneralizedMomentumObserver


def _floating_two_link():
    import newton

    b = newton.ModelBuilder()
    base = b.add_link(xform=wp.transform((0.0, 0.0, 5.0), wp.quat_identity()), mass=2.0)
    b.add_shape_box(base, hx=0.2, hy=0.1, hz=0.05)
    link = b.add_link(xform=wp.transform((0.3, 0.0, 5.0), wp.quat_identity()), mass=0.5)
    b.add_shape_capsule(link, radius=0.03, half_height=0.1)
    j0 = b.add_joint_free(base)
    j1 = b.add_joint_revolute(
        base, link, axis=(0.0, 1.0, 0.0),
        parent_xform=wp.transform((0.2, 0.0, 0.0), wp.quat_identity()),
        child_xform=wp.transform((-0.1, 0.0, 0.0), wp.quat_identity()),
    )
    b.add_articulation([j0, j1])
    return b.finalize("cpu")


def test_gm_observer_recovers_constant_base_force():
    import newton

    model = _floating_two_link()
    solver = newton.solvers.SolverMuJoCo(model, disable_contacts=True)
    s0, s1, control = model.state(), model.state(), model.control()
    s0.joint_qd.assign(np.array([0.1, 0.2, -0.3, 0.5, -0.4, 0.3, 1.0], np.float32))  # tumbling, swinging
    newton.eval_fk(model, s0.joint_q, s0.joint_qd, s0)
    force = np.array([3.0, -2.0, 4.0], np.float32)
    dt = 0.005
    observer = GeneralizedMomentumObserver(model, dt, cutoff=40.0)
    estimates = []
    for _ in range(120):
        # a known joint torque (a PD holding the link) is actuation, not a disturbance
        q, qd = s0.joint_q.numpy()[7], s0.joint_qd.numpy()[6]
        torque = np.array([0, 0, 0, 0, 0, 0, 0.3 - 2.0 * q - 0.1 * qd], np.float32)
        control.joint_f.assign(torque)
        body_f = np.zeros((model.body_count, 6), np.float32)
        body_f[0, :3] = force
        s0.body_f.assign(body_f)
        solver.step(s0, s1, control, None, dt)
        s0, s1 = s1, s0
        estimates.append(observer.update(s0, torch.as_tensor(torque).view(1, -1)).clone())
    first, last = estimates[0][0], estimates[-1][0]
    assert first.abs().max() < 1e-3  # the filter starts at zero
    expected = torch.tensor([3.0, -2.0, 4.0, 0.0, 0.0, 0.0, 0.0])
    torch.testing.assert_close(last, expected, atol=0.02, rtol=0.0)
    # low-pass: after one time constant (25 ms) the estimate has risen most, not all, of the way
    rise = estimates[4][0][:3] / expected[:3]
    assert (rise > 0.4).all() and (rise < 0.95).all()

"""Randomized body-force disturbances on the base (paper Sec. IV-C).

The schedule runs once per policy step; the force is written into ``State.body_f`` every
physics substep. Forces are world-frame and act at the base COM, the disturbance model of the paper.
"""

import warp as wp

__all__ = ["advance_disturbance_schedule", "advance_force_curriculum", "apply_base_force", "reset_disturbance_schedule"]


# The RNG state is advanced in place by wp.randf, so it is drawn here in the kernels: a wp.func
# receives the state by value and would hand every caller the same number.


@wp.kernel
def reset_disturbance_schedule(
    reset_mask: wp.array(dtype=wp.bool),
    disturbed_fraction: float,
    duration_range: wp.vec2,
    impulse_interval: float,
    rng_state: wp.array(dtype=wp.uint32),
    disturbed: wp.array(dtype=wp.int32),
    force: wp.array(dtype=wp.vec3),
    time_left: wp.array(dtype=wp.float32),
    impulse_timer: wp.array(dtype=wp.float32),
):
    """Start a new episode's schedule for the masked envs.

    Each env is disturbed this episode with probability ``disturbed_fraction``; the first force
    starts after a random calm period of up to one maximal duration [s].
    """
    i = wp.tid()
    if not reset_mask[i]:
        return
    s = rng_state[i]
    is_disturbed = 0
    if wp.randf(s) < disturbed_fraction:
        is_disturbed = 1
    disturbed[i] = is_disturbed
    force[i] = wp.vec3(0.0)
    time_left[i] = wp.randf(s, 0.0, duration_range[1])
    impulse_timer[i] = wp.randf(s, 0.0, impulse_interval)
    rng_state[i] = s


@wp.kernel
def advance_force_curriculum(rate: float, force_scale: wp.array(dtype=wp.float32)):
    """Grow the share of the force range in use by ``rate`` per policy step, up to 1 (one thread)."""
    force_scale[0] = wp.min(force_scale[0] + rate, 1.0)


@wp.kernel
def advance_disturbance_schedule(
    dt: float,
    force_lo: wp.vec3,
    force_hi: wp.vec3,
    force_scale: wp.array(dtype=wp.float32),
    duration_range: wp.vec2,
    impulse_interval: float,
    impulse_max: wp.vec3,
    pull: wp.array(dtype=wp.vec3),
    rng_state: wp.array(dtype=wp.uint32),
    disturbed: wp.array(dtype=wp.int32),
    force: wp.array(dtype=wp.vec3),
    time_left: wp.array(dtype=wp.float32),
    impulse_timer: wp.array(dtype=wp.float32),
    impulse: wp.array(dtype=wp.vec3),
    force_ext: wp.array(dtype=wp.vec3),
):
    """Advance every env's schedule by one policy step of ``dt`` [s].

    A disturbed env holds a force drawn uniformly from ``force_scale[0] * [force_lo, force_hi]`` [N] for a duration
    drawn from ``duration_range`` [s], then draws the next one. An impulse of up to ``impulse_max``
    [N·s] per axis fires every ``impulse_interval`` [s] (0 disables). ``force_ext`` receives the
    force in effect: the scheduled force plus the constant ``pull`` [N].
    """
    i = wp.tid()
    s = rng_state[i]
    f = wp.vec3(0.0)
    if disturbed[i] != 0:
        t = time_left[i] - dt
        f = force[i]
        if t <= 0.0:
            fx = wp.randf(s, force_lo[0], force_hi[0])
            fy = wp.randf(s, force_lo[1], force_hi[1])
            fz = wp.randf(s, force_lo[2], force_hi[2])
            f = force_scale[0] * wp.vec3(fx, fy, fz)
            t = wp.randf(s, duration_range[0], duration_range[1])
        time_left[i] = t
    force[i] = f
    force_ext[i] = f + pull[i]

    j = wp.vec3(0.0)
    if impulse_interval > 0.0:
        timer = impulse_timer[i] - dt
        if timer <= 0.0:
            jx = wp.randf(s, -impulse_max[0], impulse_max[0])
            jy = wp.randf(s, -impulse_max[1], impulse_max[1])
            jz = wp.randf(s, -impulse_max[2], impulse_max[2])
            j = wp.vec3(jx, jy, jz)
            timer = impulse_interval
        impulse_timer[i] = timer
    impulse[i] = j
    rng_state[i] = s


@wp.kernel
def apply_base_force(
    force_ext: wp.array(dtype=wp.vec3),
    impulse: wp.array(dtype=wp.vec3),
    apply_impulse: int,
    substep_dt: float,
    base_body: wp.array(dtype=wp.int32),
    body_f: wp.array(dtype=wp.spatial_vector),
):
    """Write each env's disturbance into ``body_f`` of its base [N, N·m].

    The base entry is assigned, not accumulated: this kernel owns it. An impulse [N·s] is spread
    over the one substep in which ``apply_impulse`` is set.
    """
    i = wp.tid()
    f = force_ext[i]
    if apply_impulse != 0:
        f = f + impulse[i] / substep_dt
    body_f[base_body[i]] = wp.spatial_vector(f, wp.vec3(0.0))

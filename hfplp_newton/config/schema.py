"""The configuration schema: one dataclass per section, with defaults and SI units.

Every key a task file or an override may set is a field here; :mod:`hfplp_newton.config.loading`
checks keys and types against these classes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


class ConfigError(ValueError):
    """A configuration value or key is invalid; the message names it."""


@dataclass
class SimCfg:
    """Physics: Newton's MuJoCo-Warp solver stepped ``decimation`` times per policy step."""

    dt: float = 0.005
    """Physics timestep [s]."""
    decimation: int = 4
    """Physics substeps per policy step (50 Hz policy at dt = 5 ms)."""
    use_mujoco_contacts: bool = True
    """MuJoCo's collision detection; False uses Newton's collision pipeline."""
    nconmax: int = 48
    """Contact capacity per world (MuJoCo-Warp pools it over worlds); see ``on_contact_overflow``."""
    njmax: int = 96
    """Constraint-row capacity per world. Falling Go2s with random actions and forces used at most 36
    rows on a plane and on rough terrain; the solver's cost grows with this capacity (CPU: -17 % at 192)."""
    iterations: int = 10
    ls_iterations: int = 10
    cone: str = "pyramidal"
    """MuJoCo friction cone: "pyramidal" or "elliptic" (the shipped Menagerie Go2's)."""
    impratio: float = 1.0
    """MuJoCo's ratio of frictional to normal constraint impedance (the shipped Menagerie Go2: 100, with an
    elliptic cone; higher resists slip harder)."""
    capture_graph: bool = True
    """Record the substeps once as a Warp graph and replay it (GPU and CPU)."""
    capture_env_step: bool = False
    """Record the whole env step (torch terms, masked resets and substeps) as one CUDA graph (CUDA only);
    steps that synchronize (contact-capacity check, command curriculum) still run eagerly."""
    overflow_check_interval: int = 100
    """Policy steps between contact-capacity checks (each check synchronizes the device)."""
    on_contact_overflow: str = "count"
    """What a check that finds dropped contacts does: "count" (count it, log it as
    ``Metrics/contact_overflows``, warn once and go on; training writes a checkpoint at the first)
    or "raise" (:class:`~hfplp_newton.sim.ContactCapacityError`, naming the keys to raise)."""


@dataclass
class RobotCfg:
    """The robot asset and the joint and contact bookkeeping the task needs."""

    scene: str = "go2.usda"
    """USD scene of the robot: a path, or a file name in the package's scenes/."""
    base_body: str = "base"
    foot_shapes: list[str] = field(default_factory=lambda: ["FL", "FR", "RL", "RR"])
    """Shape names of the feet, in observation order."""
    penalized_contact_shapes: list[str] = field(default_factory=lambda: ["*_thigh/*", "*_calf/*_geom_*"])
    """Shapes whose contacts the collision reward counts (``body/shape`` or ``shape`` globs)."""
    termination_contact_shapes: list[str] = field(default_factory=lambda: ["base/*"])
    """Shapes whose contact ends the episode."""
    terrain_collision_shapes: list[str] = field(
        default_factory=lambda: ["base/base_geom_0", "*_thigh/*", "FL", "FR", "RL", "RR"]
    )
    """Shapes that collide with terrain (``body/shape`` or ``shape`` globs); the rest collide with nothing."""
    default_joint_pos: dict[str, float] = field(
        default_factory=lambda: {
            "FL_hip_joint": 0.1,
            "RL_hip_joint": 0.1,
            "FR_hip_joint": -0.1,
            "RR_hip_joint": -0.1,
            "F?_thigh_joint": 0.8,
            "R?_thigh_joint": 1.0,
            "*_calf_joint": -1.5,
        }
    )
    """Default pose [rad] by joint-name glob; the first matching glob wins."""
    torque_limits: dict[str, float] = field(
        default_factory=lambda: {"*_hip_joint": 23.7, "*_thigh_joint": 23.7, "*_calf_joint": 45.43}
    )
    """Motor torque limits [N·m] by joint-name glob (Menagerie Go2)."""
    init_height: float = 0.42
    """Base height above the terrain at reset [m]."""
    init_yaw: list[float] = field(default_factory=lambda: [-3.14159, 3.14159])
    """Range of the base heading at reset [rad]."""
    init_joint_pos_scale: list[float] = field(default_factory=lambda: [0.5, 1.5])
    """Reset joint positions are the default pose times a factor from this range (legged_gym)."""
    init_base_vel: float = 0.5
    """Reset base twist components are drawn from [-init_base_vel, init_base_vel] [m/s, rad/s]."""
    init_xy_offset: float = 1.0
    """On heightfield terrain, the spawn is this far [m] (per axis, at most) from the sub-terrain centre."""
    joint_damping: float | None = 0.0
    """Passive joint damping [N·m·s/rad]; None keeps the scene's value (the actuator's Kd is separate)."""
    joint_friction: float | None = 0.0
    """Joint friction loss [N·m]; None keeps the scene's value."""


@dataclass
class PropsCfg:
    """Extra USD scenes (bodies, joints) added to every world beside the robot, e.g. an impact pendulum."""

    scenes: list[str] = field(default_factory=list)
    """USD files: paths, or file names in the package's scenes/."""
    offset: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Translation of the props from each env's spawn point [m]."""


@dataclass
class ActuatorCfg:
    """Hybrid actuator (paper Eq. 6): tau = m (tau_ff + Kp (q_ref - q) - Kd qd) + delta_tau."""

    mode: str = "hybrid"
    """"hybrid": 24 actions (q_ref, tau_ff), HFPLP; "position": 12 actions (q_ref), DreamWaQ."""
    kp: float = 20.0
    kd: float = 0.5
    position_scale: float = 0.25
    """q_ref = default pose + position_scale * a [rad]."""
    torque_scale: float = 5.0
    """tau_ff = feed-forward offset + torque_scale * a [N·m]."""
    feedforward_offset: str = "none"
    """The zero of tau_ff: "none" (0 N·m) or "stance" (the torques that hold the default stance,
    :func:`hfplp_newton.stance.stance_torques`), as the default pose is the zero of q_ref."""
    clip_actions: float = 100.0
    pd_fraction: float = 1.0
    """alpha in (0, 1]: the share of the policy's PD error e = q_ref - q that the motors' PD is sent, with q the
    joint positions the policy observed. The rest moves into the feed-forward torque: the motors get q_ref' = q +
    alpha e and tau_ff' = tau_ff + kp (1 - alpha) e, so at the nominal ``kp`` every substep's torque is that of the
    policy's (q_ref, tau_ff) and a gain error moves it by alpha of what it would (the deploy loop's ``pd_fraction``,
    docs/sim2sim.md 2026-12-22). The policy's actions, and the terms on them, stay as they are; joint_tracking
    charges q_ref'. 1: the targets as the policy sends them (the paper's law). Hybrid mode only."""


@dataclass
class DisturbanceCfg:
    """Body forces on the base COM, world frame (paper Sec. IV-C)."""

    enabled: bool = False
    disturbed_fraction: float = 0.6
    force_min: list[float] = field(default_factory=lambda: [-100.0, -100.0, -200.0])
    force_max: list[float] = field(default_factory=lambda: [100.0, 100.0, 0.0])
    duration_s: list[float] = field(default_factory=lambda: [1.0, 4.0])
    impulse_interval_s: float = 0.0
    """Seconds between impulse pushes; 0 disables them."""
    impulse_max: list[float] = field(default_factory=lambda: [5.0, 5.0, 0.0])
    """Largest impulse per axis [N·s]."""
    pull: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Constant force on every env [N] (evaluation pulls)."""
    payload_mass: float = 0.0
    """Mass added to the base [kg]; its weight is part of F_ext."""
    curriculum_steps: int = 0
    """Training only: policy steps (24 per PPO iteration by default) over which the random force range
    grows linearly from zero to [force_min, force_max] (the paper's curriculum on task difficulty);
    0 applies the full range from the start. Play and evaluation always use the full range."""


@dataclass
class TerrainCfg:
    """A curriculum grid of heightfield sub-terrains, or a plane."""

    kind: str = "plane"
    """"plane" or "heightfield"."""
    num_rows: int = 10
    """Difficulty levels."""
    num_cols: int = 7
    """Columns, assigned to types by ``proportions``."""
    size: float = 8.0
    """Sub-terrain edge length [m]."""
    cell_size: float = 0.1
    """Heightfield spacing [m]."""
    border: float = 4.0
    """Flat border around the grid [m]."""
    proportions: dict[str, float] = field(
        default_factory=lambda: {
            "flat": 0.1,
            "rough": 0.15,
            "slope_up": 0.15,
            "slope_down": 0.15,
            "stairs_up": 0.15,
            "stairs_down": 0.15,
            "obstacles": 0.15,
        }
    )
    rough_amplitude: list[float] = field(default_factory=lambda: [0.02, 0.08])
    """Random rough height amplitude [m] at the easiest and hardest level."""
    max_slope: float = 0.4
    """Slope gradient (rise over run) at the hardest level."""
    step_height: list[float] = field(default_factory=lambda: [0.05, 0.18])
    step_width: float = 0.31
    obstacle_height: list[float] = field(default_factory=lambda: [0.05, 0.2])
    curriculum: bool = True
    max_init_level: int = 4
    friction: float = 1.0
    scan_x: list[float] = field(default_factory=lambda: [-0.8, 0.8])
    scan_y: list[float] = field(default_factory=lambda: [-0.5, 0.5])
    scan_spacing: float = 0.1
    seed: int = 1


@dataclass
class CommandCfg:
    resampling_time_s: float = 10.0
    lin_vel_x: list[float] = field(default_factory=lambda: [-1.0, 1.0])
    lin_vel_y: list[float] = field(default_factory=lambda: [-1.0, 1.0])
    ang_vel_yaw: list[float] = field(default_factory=lambda: [-1.0, 1.0])
    standing_fraction: float = 0.05
    """Share of envs commanded to stand still."""
    curriculum: bool = False
    """legged_gym's command curriculum: once per episode length, widen ``lin_vel_x`` by 0.5 m/s at
    each end when the envs that reset tracked well (see ``curriculum_threshold``)."""
    max_curriculum: float = 1.0
    """Bound of the widened ``lin_vel_x`` range [m/s]."""
    curriculum_threshold: float = 0.8
    """Share of the largest possible tracking_lin_vel reward an episode must earn to widen the range."""


@dataclass
class ObsCfg:
    """Observation terms by name (see ``hfplp_newton.mdp.observations``); scales and noise per term."""

    policy: list[str] = field(
        default_factory=lambda: [
            "base_ang_vel",
            "projected_gravity",
            "velocity_command",
            "joint_pos",
            "joint_vel",
            "joint_torque",
            "last_action",
        ]
    )
    history_length: int = 5
    privileged: list[str] = field(
        default_factory=lambda: ["base_lin_vel", "height_scan", "foot_contact", "foot_clearance", "external_force"]
    )
    """Appended to the noise-free current observation to form the critic's input."""
    labels: list[str] = field(
        default_factory=lambda: ["base_lin_acc", "base_ang_acc", "foot_contact_forces", "external_force"]
    )
    scales: dict[str, float] = field(
        default_factory=lambda: {
            "base_lin_vel": 2.0,
            "base_ang_vel": 0.25,
            "velocity_command": 1.0,
            "joint_pos": 1.0,
            "joint_vel": 0.05,
            "joint_torque": 0.05,
            "height_scan": 5.0,
            "external_force": 0.01,
            "foot_contact_forces": 0.01,
            "joint_damping": 0.5,  # the randomized joint dynamics to O(1): 0-2.5 N·m·s/rad, 0-0.3 N·m, 0.005-0.02 kg·m^2
            "joint_friction": 3.0,
            "joint_armature": 50.0,
        }
    )
    noise: dict[str, float] = field(
        default_factory=lambda: {
            "base_ang_vel": 0.2,
            "projected_gravity": 0.05,
            "joint_pos": 0.01,
            "joint_vel": 1.5,
            "joint_torque": 0.5,
        }
    )
    """Uniform noise half-width per term, before scaling."""
    clip: float = 100.0
    odometry_contact_force: float = 1.0
    """The vertical foot force [N] above which the stance legs' odometry (``train.actor.velocity_input =
    "odometry"``) counts a foot as standing; the deploy loop reads it from ``deploy.json``. The rewards' and the
    critic's ``foot_contact`` keep ``CONTACT_FORCE_THRESHOLD`` (1 N)."""
    odometry_frames: int = 1
    """The ``"odometry"`` observation as the mean of the stance odometry over the last N policy frames (after a
    reset, of the frames since): 1, the newest alone. More smooths its per-frame noise (0.25 m/s rms in the walk
    test) for a speed loop through it, at (N - 1) / 2 frames of lag. The deploy loop takes 1 only."""
    odometry_fade_in_s: float = 0.0
    """[s] after each reset, the ``"odometry"`` observation's v_x and v_y blend linearly from the velocity command to
    the estimate (``leg_kinematics.fade_in``): a speed loop written into the weights (``train.speed_feedback_gain``)
    then asks for the command itself at the start from standstill and closes fully after this time. The deploy loop
    does the same from its start (``deploy.json`` carries it). 0: the estimate from the first frame."""


@dataclass
class RewardCfg:
    """Reward weights by term (``hfplp_newton.mdp.rewards``); terms are scaled by the policy dt."""

    weights: dict[str, float] = field(
        default_factory=lambda: {
            "tracking_lin_vel": 1.0,
            "tracking_ang_vel": 0.5,
            "lin_vel_z": -2.0,
            "ang_vel_xy": -0.05,
            "orientation": -0.2,
            "dof_acc": -2.5e-7,
            "collision": -1.0,
            "action_rate": -0.01,
            "joint_power": -2e-5,
            "feet_air_time": 1.0,
            "dof_pos_limits": -10.0,
            "joint_tracking": -0.2,
            "termination": -10.0,
            # DreamWaQ's four further terms, off: at their paper weights (base_height -1.0,
            # smoothness -0.01, power_distribution -1e-5, foot_clearance -0.01) a position policy
            # with the base velocity in its input tracked at 0.33 m/s error after 225 iterations on an
            # H100 (2048 envs, flat), against 0.15 m/s without them (docs/training.md, sweep 2).
            "base_height": 0.0,
            "smoothness": 0.0,
            "power_distribution": 0.0,
            "foot_clearance": 0.0,
        }
    )
    ramp_steps: dict[str, int] = field(default_factory=dict)
    """Weight curriculum: term -> policy steps over which its weight grows linearly from 0 to
    ``weights[term]`` in a fresh training run (24 steps per iteration: 4800 is 200 iterations)."""
    tracking_sigma: float = 0.25
    joint_tracking_target: str = "sampled"
    """Which q_ref joint_tracking charges: "sampled" (the applied action, exploration noise
    included), "mean" (the policy's mean action while training; the applied one otherwise) or
    "centered" (the sampled charge less the sample's own noise square, (q_ref - q)^2 - (q_ref -
    q_ref_mean)^2: its mean over the noise is the "mean" charge, and each sample still tells PPO which
    way q_ref should move, which the "mean" charge does not)."""
    action_terms_target: str = "sampled"
    """Which actions action_rate and smoothness charge: "sampled" (the applied ones; the exploration
    noise adds 2 sigma^2 per action to E|a_t - a_{t-1}|^2 and 6 sigma^2 to the second difference) or
    "mean" (the policy's mean actions while training; the applied ones otherwise)."""
    base_height_target: float = 0.30
    foot_clearance_target: float = 0.08
    air_time_target: float = 0.5
    """Swing duration [s] above which feet_air_time pays."""
    soft_dof_pos_limit: float = 0.9
    only_positive: bool = True
    """Clip the summed reward at zero (legged_gym); the termination term is added after the clip."""


@dataclass
class TerminationCfg:
    """When an episode ends by a fall: any one of the three rules below (or a non-finite state).

    Contact counts only against the terrain (plane or heightfield): a prop, payload or pendulum
    pressing on the robot is a disturbance, not a fall.
    """

    episode_length_s: float = 20.0
    base_contact: bool = True
    """Terminate when a termination shape (``env.robot.termination_contact_shapes``) touches the terrain."""
    max_tilt: float = 1.0
    """Terminate when the base's up axis leans more than this from vertical [rad] (upside down included)."""
    min_base_height: float = 0.12
    """Terminate when the base stays lower than this above the terrain under it [m] ... (0 disables)."""
    min_base_height_s: float = 1.0
    """... for at least this long [s]."""


@dataclass
class DomainRandCfg:
    friction: list[float] = field(default_factory=lambda: [0.2, 1.25])
    """Friction of each world's shapes, sampled once per env at creation. Without ``friction_priority`` a
    contact takes the larger of the shape's and the terrain's (``env.terrain.friction``, 1.0), MuJoCo's rule."""
    friction_priority: bool = False
    """Give the worlds' shapes a higher MuJoCo geom priority than the terrain, so that a contact's friction
    is the drawn one, also below the terrain's. Off here and in the task files so that runs load and resume
    as they trained: every run to 2026-12-20 drew [0.2, 1.25] but met max(draw, 1.0) (docs/training.md,
    2026-12-20 midday)."""
    added_mass: list[float] = field(default_factory=lambda: [-1.0, 2.0])
    """Base mass change [kg], sampled once per env at creation."""
    com_shift: list[float] = field(default_factory=lambda: [-0.03, 0.03])
    """Base COM shift per axis [m], sampled once per env at creation."""
    motor_strength: list[float] = field(default_factory=lambda: [0.9, 1.1])
    kp_factor: list[float] = field(default_factory=lambda: [0.9, 1.1])
    kd_factor: list[float] = field(default_factory=lambda: [0.9, 1.1])
    """Motor strength and gain factors are resampled at every reset."""
    joint_damping: list[float] = field(default_factory=lambda: [0.0, 0.0])
    """Viscous damping of each actuated joint [N·m·s/rad], per env and joint at creation, replacing
    the scene's ``env.robot.joint_damping`` (the shipped Menagerie Go2 has 2). Off here so that runs
    saved before it existed load as they trained; the stage-1 task files turn it on."""
    joint_friction: list[float] = field(default_factory=lambda: [0.0, 0.0])
    """Friction loss of each actuated joint [N·m], per env and joint at creation (Menagerie: 0.2)."""
    armature_factor: list[float] = field(default_factory=lambda: [1.0, 1.0])
    """Factor on the scene's joint armature (the Go2's rotor inertia, 0.01 kg·m²), per env and joint."""


@dataclass
class EnvCfg:
    num_envs: int = 4096
    seed: int = 1
    sim: SimCfg = field(default_factory=SimCfg)
    robot: RobotCfg = field(default_factory=RobotCfg)
    props: PropsCfg = field(default_factory=PropsCfg)
    actuator: ActuatorCfg = field(default_factory=ActuatorCfg)
    disturbance: DisturbanceCfg = field(default_factory=DisturbanceCfg)
    terrain: TerrainCfg = field(default_factory=TerrainCfg)
    commands: CommandCfg = field(default_factory=CommandCfg)
    observations: ObsCfg = field(default_factory=ObsCfg)
    rewards: RewardCfg = field(default_factory=RewardCfg)
    terminations: TerminationCfg = field(default_factory=TerminationCfg)
    domain_rand: DomainRandCfg = field(default_factory=DomainRandCfg)


@dataclass
class TrainCfg:
    """rsl-rl runner configuration; the dicts are passed to rsl-rl as they are."""

    max_iterations: int = 1500
    num_steps_per_env: int = 24
    save_interval: int = 50
    experiment_name: str = "hfplp"
    run_name: str = ""
    logdir: str = "logs"
    fine_tuned_from: str = ""
    """Set by ``hfplp-train --fine-tune``: the checkpoint the run started from (absolute path, so a second
    phase names its first); "" for a run from scratch."""
    torch_compile_mode: str = ""
    """``torch.compile`` for the actor and critic (rsl-rl's ``torch_compile_mode``): "" (off), "default"
    or "max-autotune-no-cudagraphs"."""
    fused_optimizer: bool = False
    """PPO's Adam (and AuxiliaryPPO's) as one fused kernel per step (``torch.optim.Adam(fused=True)``) instead
    of rsl-rl's per-tensor foreach kernels: the same update, fewer launches in the learning phase."""
    tf32_update: bool = False
    """PPO's update (with the auxiliary networks' own) runs its float32 matmuls on TF32 tensor cores
    (``torch.backends.cuda.matmul.allow_tf32``, 10-bit mantissa); the rollouts, the env and every exported policy
    stay in full float32. At 16384 envs the update's matmuls are about 7.6 TFLOP per iteration: at least 0.11 s of
    its 0.29 s at an H100's 67 TFLOP/s float32 peak, against a few hundredths on TF32. No effect on the CPU."""
    graphed_update: bool = False
    """PPO's minibatch update recorded once as a CUDA graph and replayed for every minibatch, with the adaptive
    learning rate kept on the device and the losses read once per update (``hfplp_newton.rl.graphed_update``):
    rsl-rl's update, step for step, without its ~1,300 op calls and four host reads per minibatch. Needs
    ``fused_optimizer``; a feed-forward actor and critic, no RND, symmetry, multi-GPU or ``torch_compile_mode``. On
    the CPU the same steps run eagerly."""
    graphed_auxiliary_update: bool = False
    """The auxiliary network's update (DAAC's DO, DreamWaQ's CENet: AuxiliaryPPO's own Adam after PPO's update)
    recorded once as a CUDA graph and replayed for every minibatch, its losses read once per update
    (``hfplp_newton.rl.graphed_auxiliary``): the same steps as the eager update. Needs ``fused_optimizer`` and a task
    whose actor has an auxiliary network. On the CPU the same steps run eagerly."""
    critic_warmup_iterations: int = 0
    """The run's first iterations whose PPO update trains the critic alone: the actor, its action std and PPO's
    learning rate stay as they are (an auxiliary network, CENet or the DO, still learns). For ``--fine-tune``
    from a checkpoint without a critic (an actor-only slim one), whose fresh critic would otherwise steer the
    policy with random advantages."""
    speed_feedback_gain: float = 0.0
    """The gain k of a proportional loop on the base speed in the actor's weights (``reparam.add_speed_feedback``): the
    policy acts on the command c + k (c - v) in v_x and v_y, v the stance legs' odometry. A fine-tune (``--fine-tune``)
    from a checkpoint trained without the loop closes it at its start; needs ``obs_groups.actor = ["policy",
    "odometry"]``. 0: no loop."""
    speed_feedback_axes: str = "xy"
    """The planar command components the speed loop corrects: ``"xy"`` (v_x and v_y), ``"x"`` or ``"y"``; the others
    reach the policy as commanded."""
    episode_log_per_rollout: bool = True
    """rsl-rl's bookkeeping of the ended episodes (the logged mean reward and episode length) moved to the host once
    per rollout instead of at every env step (``hfplp_newton.rl.episode_log``): the same numbers, without a device
    synchronization per step. False keeps rsl-rl's own logger (the A/B of its speed)."""
    host_free_sampling: bool = True
    """The rollout's action draw without rsl-rl's host read (``torch.normal``'s check that std >= 0, one device
    synchronization per env step; ``hfplp_newton.rl.sampling``): the same random numbers and actions. False keeps
    rsl-rl's draw (the A/B of its speed)."""
    check_for_nan: bool = True
    """rsl-rl's check of every env output for NaN at every step (one host synchronization per
    observation group). The env terminates and resets a world whose state turns non-finite on its own
    (``non_finite_rate`` in progress.csv), so a GPU run may switch it off for speed."""
    algorithm: dict[str, Any] = field(
        default_factory=lambda: {
            "class_name": "PPO",
            "num_learning_epochs": 5,
            "num_mini_batches": 4,
            "clip_param": 0.2,
            "gamma": 0.99,
            "lam": 0.95,
            "value_loss_coef": 1.0,
            "entropy_coef": 0.01,
            "learning_rate": 1e-3,
            "max_grad_norm": 1.0,
            "schedule": "adaptive",
            "desired_kl": 0.01,
        }
    )
    actor: dict[str, Any] = field(
        default_factory=lambda: {
            "class_name": "MLPModel",
            "hidden_dims": [512, 256, 128],
            "activation": "elu",
            "obs_normalization": False,
            # legged_gym's 1.0: at 0.5 no stage-1 policy left the standing optimum (docs/training.md)
            "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": 1.0, "std_type": "scalar"},
        }
    )
    critic: dict[str, Any] = field(
        default_factory=lambda: {
            "class_name": "MLPModel",
            "hidden_dims": [512, 256, 128],
            "activation": "elu",
            "obs_normalization": False,
        }
    )
    obs_groups: dict[str, list[str]] = field(
        default_factory=lambda: {"actor": ["policy"], "critic": ["critic"]}
    )


@dataclass
class DAACCfg:
    """Stage 2: DAAC on a frozen base policy (paper Sec. IV-B); off while ``base_checkpoint`` is empty."""

    base_checkpoint: str = ""
    """Stage-1 checkpoint (file or run directory) of the frozen HFPLP or DreamWaQ policy."""
    torque_scale: float = 3.0
    """delta_tau = torque_scale * action [N·m]."""


@dataclass
class TaskCfg:
    """A whole task: environment plus training."""

    name: str = "hfplp"
    description: str = ""
    env: EnvCfg = field(default_factory=EnvCfg)
    train: TrainCfg = field(default_factory=TrainCfg)
    daac: DAACCfg = field(default_factory=DAACCfg)

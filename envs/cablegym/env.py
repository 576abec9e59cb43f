"""`CableRobotEnv`: the KNTU planar cable robot as a Gymnasium environment."""

from __future__ import annotations

import copy
import math
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import EzPickle

from cablegym import _core
from cablegym.config import (
    OPTION_SPECS,
    _is_number,
    check_option_names,
    check_reset_options,
    draw_seed,
    env_options,
    episode_options,
    new_core,
    own_options,
    pose_rows,
    resolve_aliases,
    seed_array,
    validate_action,
)
from cablegym.core_io import decode_info, new_info_rows, single_info, single_spaces

if TYPE_CHECKING:
    # Imported where first drawn (`render`): matplotlib more than doubles the time of
    # `import cablegym` and is needed only for rendering.
    from cablegym.rendering import CableRobotRenderer


# The constructor's words for a valid mass, for reset's refusal of a NaN one.
_MASS_VALID = next(s["valid"] for s in OPTION_SPECS if s["name"] == "mass")


class CableRobotEnv(gym.Env[np.ndarray, np.ndarray], EzPickle):
    r"""
    ## Description
    The KNTU planar cable-driven parallel robot of Taherkhani, Eftekhari & Fakharian's *Designing
    and simulation of a sliding mode controller for a cable-driven parallel-planar robot*: a
    platform of mass m (default 2.5 kg) moving in a vertical plane (x right, y up, φ
    counter-clockwise), held by four cables wound on drum motors at the corners of a 2.1 m ×
    2.24 m frame — three degrees of freedom, four actuators, one degree of redundancy (another
    planar four-cable robot: `anchors`, `attachments`, `drum_radius`, `motor_inertia`,
    `tension_max`). Cables can only pull. The physics (MODEL.md §4: exact pose-dependent
    Jacobian, drum inertia, RK4) runs in Rust. By default a sliding mode controller (the *base*
    controller, on a model of the nominal 2.5 kg, `nominal_mass`) tracks the reference and the agent adds a **residual** acceleration to its command;
    the agent's job is to beat sliding mode when the true mass differs from the nominal one.

    Time structure: one agent step lasts `agent_dt` (10 ms); inside it the base controller runs
    every `control_dt` (1 ms) and the physics every `physics_dt` (RK4, 0.5 ms); the action is
    held over the step. With `action_filter_time` T > 0 the command is not the action itself but
    a first-order low-pass of it: each step it moves `1 − exp(−agent_dt/T)` of the way to the
    action (`ṙ = (a − r)/T`, exact for an action held over the step; 0 at each reset), so the
    jitter a policy passes on from noisy observations reaches the motors attenuated.

    `copy.deepcopy` copies the env exactly (its episode, state, draws and random streams: the copy
    steps and resets on as the original would); pickling rebuilds it from its constructor's
    arguments (Gymnasium's `EzPickle`, as its MuJoCo envs do), unreset.

    ## Action Space
    `Box(-1, 1, (3,), (4,) or (5,), float32)`, by `action`:

    | action              | size | meaning | unit per unit action |
    |---------------------|------|---------|----------------------|
    | `"residual"`        | 3    | task-space acceleration added to the base command before tension distribution (with `base="none"`, the whole command): (ẍ, ÿ, φ̈) | `residual_scale` m/s², m/s², rad/s² (5, 5, 5) |
    | `"residual_torque"` | 4    | motor torques added after tension distribution, cables 1–4 | `residual_torque_scale` N·m (0.2) |
    | `"torque"`          | 4    | motor torques, no base controller (`base="none"`); positive winds in | `torque_scale` N·m (2.1) |
    | `"residual_rate"`   | 3    | rate of change of the `"residual"` above: the residual r (±1 full scale, 0 at each reset) moves by `residual_rate·agent_dt·a` per step, so a constant load error is cancelled by integration and the residual stays smooth | `residual_rate` full scales/s (5) |

    With `pretension` > 0, `"residual"` and `"residual_rate"` take a fourth entry a_p (with
    `"residual_rate"`, its rate): the base controller's planning floor is raised from
    `tension_min` to `tension_min + pretension·max(a_p, 0)` for the step, which adds internal
    tension along the null space of Jᵀ (MODEL.md §7's λ) without changing the wrench; a_p ≤ 0
    adds none, so under `"residual"` a zero action leaves the base controller as it is (under
    `"residual_rate"` a zero rate holds the a_p reached, and `action_filter_time` filters a_p
    as it filters the residual). `tension_min + pretension`
    is at most `tension_max` (τ_max, 60 N by default), so the raised floor never exceeds the
    distribution's upper bound.

    With `observer_delay_action` > 0 (and an observer), they take one entry more, a_d, after
    a_p if there is one: from the step on, the observer assumes the measurement delay
    `observer_delay + observer_delay_action·a_d` (at least 0, rounded to control ticks), so a
    zero action keeps the base controller's own assumption and a policy can set the delay it
    identifies from what it observes (docs/hard_residuals.md); a_d is integrated under
    `"residual_rate"` and filtered with `action_filter_time` as a_p is. The magnitude penalty
    leaves a_d out.

    ## Observation Space
    `Box(-50, 50, (25 + action size,), float32)`, 3 more with `observe_base_command`, 2 more with
    `observe_delay_evidence` and k·(3 + action size) more with `history_length` = k; each block
    is divided by its scale and clipped to ±50 (X̃ and Ẋ̃ are the measured pose and velocity,
    `measurement_delay` late, with `pose_noise` and `velocity_noise`; the tensions are current):

    | index | observation | unit | scale |
    |-------|-------------|------|-------|
    | 0–2   | tracking error X_d − X̃ (x, y, φ) | m, m, rad | 0.01 |
    | 3–5   | error rate Ẋ_d − Ẋ̃ | m/s, m/s, rad/s | 0.1 |
    | 6–8   | leaky integral z of the error, ż = e − z/`integral_time` | m·s, m·s, rad·s | 0.01 |
    | 9–11  | measured pose X̃ | m, m, rad | 0.5 |
    | 12–14 | measured velocity Ẋ̃ | m/s, m/s, rad/s | 0.5, 0.5, 1 |
    | 15–17 | reference velocity Ẋ_d | m/s, m/s, rad/s | 0.5, 0.5, 1 |
    | 18–20 | reference acceleration Ẍ_d | m/s², m/s², rad/s² | 1 |
    | 21–24 | measured cable tensions τ̃ (with `tension_noise`), as (τ̃ − τ_max/2)/(τ_max/2) with τ_max = `tension_max` (the scale is 30 at its default 60 N) | N | 30 |
    | 25–   | previous action (`"residual_rate"`: the residual r in force; with `action_filter_time`: the filtered command) | — | 1 |

    With `observe_base_command` three entries follow the previous action: the base controller's
    own task-space acceleration command (its law's output before the residual: ẍ, ÿ, φ̈ in
    m/s², m/s², rad/s², scale 1), averaged over the last step's control ticks (0 at a reset).
    Residual policy learning gives the residual the base policy's action as an input (Silver et
    al., 2018); here it carries the load error that the base's switching term is cancelling,
    which the error alone does not show.

    With `observe_delay_evidence` (and an observer) two entries follow those: the sensors'
    delay that the observer's disturbance estimate implies, less `observer_delay`, over 5 ms (0
    for the episode's first second). An observer assuming D̂ where the sensors are D late takes
    up (D̂ − D)·Δu in its estimate, Δu the command's change per tick; regressing the estimate on
    the command's changes (high-passed over 0.03 s in the first entry, 0.3 s in the second,
    faded over 5 s) estimates D whatever D̂ was. On elastic cables the fast band reads the
    cables' lag as more delay, the slow one friction as less; which to trust is the policy's
    (`cablegym_core::observer::DelayEvidence`, docs/hard_classical.md).

    With `history_length` = k > 0, k entries follow (after the base command and the delay
    evidence, if observed), oldest
    first, each 3 + action size long: the tracking-error block (indices 0–2) and the
    previous-action block of one of the k observations before this one, as they were written
    (the newest entry is the previous observation's). With this observation's own two blocks the
    policy sees the last k + 1 errors and the commands that led to them, from which it can tell
    the plant it is on (load, cables, delay). Entries from before the episode's first
    observation are zeros.

    ## Rewards
    Per step, with e the tracking error after the step:
    `r = ½[exp(−|e_xy|²/σ₁² − e_φ²/ς₁²) + exp(−|e_xy|²/σ₂² − e_φ²/ς₂²)] − w_t·P − w_s·|a − a_prev|² − w_c·C − w_a·|c|² − w_k·S`
    where (σ₁, σ₂) = `sigma_pos`, (ς₁, ς₂) = `sigma_phi` (a narrow and a wide width, so the reward
    has a gradient far from and close to the reference), P is the mean over the step's control
    ticks of Σᵢ relu(τ_min − τᵢ)/τ_min with τ_min = `tension_min`, w_t = `tension_weight`,
    w_s = `smooth_weight` (with `action="residual_rate"` the penalty is w_s·|a|², the residual's
    change per unit of `residual_rate`; with `action_filter_time` it is the filtered command's
    change), C is the mean over the step's control ticks of the motor torques' variation
    Σᵢ |uᵢ(t) − uᵢ(t − Δt)| (N·m, the `chattering` metric over one step), w_c =
    `chatter_weight`, c is the command in force per unit action (the action; with
    `"residual_rate"` the integrated residual r; with `action_filter_time` the filtered command:
    the observation's previous-action block) and w_a = `action_weight`, which keeps a residual at
    zero where correcting the base does not pay (with `pretension`, |c|² also has max(a_p, 0)²,
    the pretension in force per unit action, which costs energy), S is
    the share of the step's physics steps with any cable slack (τᵢ ≤ 0, MODEL.md §10) and
    w_k = `slack_weight`. The components are in `info`
    (`reward_tracking`, `reward_tension`, `reward_smooth`, `reward_chattering`,
    `reward_action`, `reward_slack`: P, the smoothness term's |·|², C, |c|² and S, unweighted). A
    diverged step scores P = 4, C = 0, S = 1 and no tracking reward.

    With `reward_relative_to_base` the reward is r less r_base, the same reward of a shadow robot
    that the base controller alone steps with a zero action on the same episode: a copy of the
    robot made at its reset, so the true parameters, the reference, the sensor noise, the
    disturbances and the payload change are the same and r − r_base is what the actions gained.
    The optimal policy is the same (r_base does not depend on the actions); the part of the
    return's variance that comes from the episode's draws goes. r_base is
    `info["reward_base"]` (0 without the option). Once the shadow's own episode has ended early
    (it left the workspace, diverged, or went slack with `terminate_on_slack`), the reward is r
    until the robot's episode ends. The shadow about doubles a step's cost.

    ## Starting State
    At rest at home, the pose (0, 0, 0) in the anchors' coordinates (the KNTU frame's centre),
    offset uniformly by up to `init_pose_noise`. The true mass (`mass`), inertia (`inertia`) and
    viscous and Coulomb motor friction (`viscous_friction`, `coulomb_friction`) are each a
    number, or a range (lo, hi) drawn uniformly at every reset from the env's own random stream
    (as is every option marked "drawn per episode" below); the base controller assumes
    `nominal_mass` and `nominal_inertia` (2.5 kg, 0.05 kg·m²) and no friction but
    `friction_compensation`'s. `task` sets the
    reference: `"step_x"` (to x = 0.2 m), `"step_phi"` (to φ = π/9), `"circle"` (radius 0.2 m in
    10 s, starting 0.2 m away), `"random"` (three random sinusoids per axis, ≤ 0.25 m, ≤ 0.15
    rad and ≤ half of `workspace`, 0.05–0.3 Hz, a new one each episode) or `"custom"`
    (`reference` rows [t, x, y, φ] interpolated by quintic Hermite segments).

    `reset(options=...)` overrides options for one episode: any of
    `cablegym.config.RESET_OPTIONS` (the mass, the other drawn parameters, the noise,
    disturbance and payload options, `init_pose_noise`, `task`, `reference`) and `init_pose`
    (an absolute starting pose (x, y, φ) inside `workspace`, held at rest there), for example
    `env.reset(seed=0, options={"mass": 3.0})`, which starts the episode that
    `CableRobotEnv(**kwargs, mass=3.0).reset(seed=0)` would. A number `mass` and `init_pose`
    replace that episode's draws (without a seed the env's stream continues); the other keys
    build a fresh one-robot core (about 0.4 ms; without a seed, seeded from the env's
    `np_random`). The next reset without options returns to the env's own options. Other keys
    raise ValueError. The values are checked as the constructor checks them: a NaN `mass` or
    `init_pose` is refused (`cablegym.CableRobotVectorEnv.reset` reads NaN as "keep this
    sub-env's draw", which a single env gets by leaving the key out).

    ## Episode End
    Terminated when the platform is outside the box |x| ≤ 0.6 m, |y| ≤ 0.7 m, |φ| ≤ 0.6 rad
    (`workspace`) at the end of a step, when a cable goes slack and `terminate_on_slack`, or
    when the simulation diverges: a state component stops being finite or exceeds 10⁶ (m, rad,
    m/s, rad/s; the observation then holds the last state within that bound);
    `info["termination_reason"]` says which (`"workspace"`, `"slack"`, `"non_finite"`, or `""`).
    Truncated after `episode_time` (10 s, 1000 steps; rounded to whole steps), by the env
    itself: the registered ids add no TimeLimit, so `gym.make(..., episode_time=20)` runs 2000
    steps (a TimeLimit added with `gym.make(..., max_episode_steps=N)` ends episodes the env
    does not know have ended, without `episode_metrics`, and one beyond the env's steps never
    acts: set `episode_time` instead). Wrappers that read the horizon from
    `env.spec.max_episode_steps` (`TimeAwareObservation`, sb3-contrib's `TimeFeatureWrapper`)
    need `gym.make(..., max_episode_steps=N)` with N the env's own steps, `episode_time /
    agent_dt` (`env.unwrapped.core.max_steps`): that TimeLimit ends each episode at the step the
    env does. (The spec holds no horizon of its own because `gym.make(env.spec,
    episode_time=...)` would enforce it on the new env; with this recipe the spec holds N, so
    such a remake needs `max_episode_steps` again.)

    `info` always has `"tension"` (4 true tensions, N), `"tracking_error"` (x, y in m, φ in
    rad), `"torque"` (the 4 motor torques of the step's last control tick, N·m), `"time"`, `"mass"` (the true mass, which a payload change alters), `"slack_events"` (the
    step's entries of a cable into slack, τᵢ ≤ 0, counted at every physics step and summed over
    cables), `"slack_time_s"` (the step's time with any cable slack, s), `"infeasible_ticks"`
    (control ticks with a saturated tension distribution), `"measurement_delay"` (the
    episode's true measurement delay, s), `"observer_delay"` (the delay the base controller's
    observer assumes after the step, s: set by `observer_delay_action`, or identified with
    `observer_delay_dither`; 0 without an observer), `"reward_base"` (the shadow's reward with
    `reward_relative_to_base`, see Rewards), and, at the end of an episode,
    `"episode_metrics"` (MODEL.md §10; `slack_events` > 0 makes it a slack episode). A step
    after the episode ended raises RuntimeError until `reset()` (as the vector env's with
    autoreset disabled), so `episode_metrics` stay those of the episode that ended.

    ## Arguments
    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    | `task` | str | `"circle"` | the reference: `"step_x"`, `"step_phi"`, `"circle"`, `"random"` (new random sinusoids each episode) or `"custom"` (`reference`). |
    | `reference` | array, path or None | `None` | rows `[t, x, y, phi]`, an array or a CSV with header `t,x,y,phi`, interpolated by quintic Hermite segments, each waypoint inside `workspace`; only for `task="custom"` (s, m, m, rad). |
    | `random_max_frequency` | float | `0.3` | `task="random"`: the highest frequency of the reference's sinusoids (three per axis, each drawn from 0.05 Hz up to it; their amplitudes do not depend on it): at the default the reference moves at up to 0.5 m/s and 0.9 m/s²; its speed grows in proportion to this, its acceleration with the square (Hz; in (0.05, 2]). |
    | `plant` | str | `"rigid"` | `"rigid"` (exact J(X)), `"paper"` (the seed's constant J) or `"elastic"` (spring–damper cables that really go slack; the base controller still models rigid cables). |
    | `gravity` | bool | `True` | whether gravity (9.8 m/s²) acts along −y, as in the seed's vertical plane; `False` is the horizontal-table variant (MODEL.md §1), for the plant and the controllers' model alike. |
    | `anchors` | 4 points (x, y) | `((-1.05, 1.12), (1.05, 1.12), (-1.05, -1.12), (1.05, -1.12))` | the frame's cable anchors A_i, four points (x, y) in the world frame, one per cable (the default is the KNTU robot's, MODEL.md §2: upper left, upper right, lower left, lower right), for the plant and the controllers' model alike (`anchor_error` moves the plant's); the home pose (0, 0, 0) must hold the platform in wrench closure; every reference, `init_pose` and `workspace` are in this frame (m; in [-100, 100]). |
    | `attachments` | 4 points (x, y) | `((-0.155, 0.0), (0.155, 0.0), (-0.155, 0.0), (0.155, 0.0))` | the cables' attachment points B_i on the platform, four points (x, y) in the platform's frame (its origin is the tracked point P), in the order of `anchors` (the default is the KNTU robot's) (m; in [-100, 100]). |
    | `drum_radius` | float | `0.035` | the drums' radius r (the KNTU robot's by default), for the plant and the controllers' model alike; `torque_scale` and `residual_torque_scale` do not follow it (m; in [0.001, 1]). |
    | `motor_inertia` | float | `0.000243` | each drum's inertia I_m as seen at the drum (seed eq. (5): the KNTU robot's by default), for the plant and the controllers' model alike (kg·m²; in (0, 1]). |
    | `nominal_mass` | float | `2.5` | the platform mass the base controller's model assumes (the seed's 2.5 kg; `mass` is the plant's) (kg; in [0.1, 1000]). |
    | `nominal_inertia` | float | `0.05` | the platform inertia about P the base controller's model assumes (`inertia` is the plant's) (kg·m²; in (0, 100]). |
    | `base` | str or None | `None` | base controller: `"smc"` (boundary layer), `"smc_sign"`, `"pid"`, `"smc_integral"` (boundary layer with integral action) or `"none"` (with a residual action, the action is then the whole task-space command: a controller of one's own, docs/your_controller.md); None picks the only valid one for `action="torque"`, `"none"`, and `"smc"` for the other actions. |
    | `integral_gain` | float or 3 floats | `(40.0, 40.0, 40.0)` | `base="smc_integral"`: integral gain Λ_I of its sliding surface S = ė + Λe + Λ_I∫e for x, y, φ (docs/results.md, "Tuning the integral SMC"); the other bases ignore it (1/s²; in [0, 1e4]). |
    | `boundary_layer` | float or 3 floats | `(0.02, 0.02, 0.02)` | `base="smc"` or `"smc_integral"`: width Φ of the boundary layer of sat(S/Φ) for x, y, φ; inside it the surface is fed back with gain K/Φ (a wider layer is a softer loop); the other bases ignore it (m/s, m/s, rad/s; in [1e-4, 10]). |
    | `sliding_slope` | float or 3 floats | `(5.0, 5.0, 5.0)` | `base="smc"` or `"smc_sign"`: slope Λ of the sliding surface S = ė + Λe for x, y, φ; on the surface the error decays as exp(−Λt); the integral law keeps its own Λ = 8, tuned with its integral gain, and the other bases ignore it (1/s; in [0.1, 100]). |
    | `switching_gain` | float or 3 floats | `(2.0, 5.0, 2.0)` | `base="smc"`, `"smc_sign"` or `"smc_integral"`: switching gain K of K ⊙ sat(S/Φ) for x, y, φ (the default is seed eq. (36)'s bound for a mass error up to 1 kg, MODEL.md §8); far from the surface it sets how fast the error closes (the error's rate approaches K/Λ), inside the boundary layer the loop gain is K/Φ; the other bases ignore it (m/s², m/s², rad/s²; in [0, 1000]). |
    | `action` | str | `"residual"` | `"residual"`, `"residual_rate"`, `"residual_torque"` or `"torque"` (see Action Space). |
    | `agent_dt` | float | `0.01` | agent step; `metadata["render_fps"]` is 1/`agent_dt` (s; in [1e-4, 1]). |
    | `control_dt` | float | `0.001` | base controller period; divides `agent_dt` (s; in [1e-5, 0.1]). |
    | `physics_dt` | float | `0.0005` | RK4 step; divides `control_dt` (and, for `plant="elastic"`, is at most 0.5/ω of its stiffest mode at the stiffest `cable_stiffness`, the `cable_damping` and the most `viscous_friction`, where RK4 stays accurate: up to about 1.4·10⁵ N, and 340 N·s/m of damping with the drums' friction reflected to the cables, D/r², at the default step) (s; in [1e-6, 0.005]). |
    | `episode_time` | float | `10.0` | episode length before truncation, at least `agent_dt`; rounded to whole agent steps (s; in (0, 1e6]). |
    | `residual_scale` | float or 3 floats | `(5.0, 5.0, 5.0)` | residual acceleration per unit action (m/s², m/s², rad/s²; ≥ 0). |
    | `residual_rate` | float | `5.0` | `"residual_rate"` mode: the residual's speed at a full action, in full scales (`residual_scale`) per second (1/s; in [0, 1e4]). |
    | `action_filter_time` | float | `0.0` | time constant of a first-order low-pass filter from the action to the command; 0 passes the action through; not with `"residual_rate"` (s; in [0, 1000]). |
    | `residual_torque_scale` | float | `0.2` | residual motor torque per unit action (N·m; ≥ 0). |
    | `torque_scale` | float | `2.1` | motor torque per unit action in `"torque"` mode (the default is the KNTU robot's r·τ_max) (N·m; ≥ 0). |
    | `mass` | float or (float, float) | `2.5` | true platform mass; training uses (1.5, 3.5) (kg; in [0.1, 1000]; (lo, hi): drawn per episode). |
    | `inertia` | float or (float, float) | `0.05` | true platform inertia (kg·m²; in (0, 100]; (lo, hi): drawn per episode). |
    | `viscous_friction` | float or (float, float) | `0.0` | true viscous motor friction (N·m·s/rad; in [0, 10]; (lo, hi): drawn per episode). |
    | `init_pose_noise` | float or 3 floats | `(0.0, 0.0, 0.0)` | half-widths of the uniform initial pose offset from home, each at most `workspace`'s (m, m, rad; in [0, 0.3]; per episode). |
    | `pose_noise` | float or 3 floats | `(0.0, 0.0, 0.0)` | standard deviation of the measured pose's noise (the observation's and the base controller's, each its own draw) (m, m, rad; in [0, 1]). |
    | `velocity_noise` | float or 3 floats | `(0.0, 0.0, 0.0)` | standard deviation of the measured velocity's noise (the observation's and the base controller's, each its own draw; the controller's observer and delay identifier read the controller's) (m/s, m/s, rad/s; in [0, 10]). |
    | `tension_noise` | float | `0.0` | standard deviation of the observed tensions' noise (N; in [0, 1000]). |
    | `integral_time` | float | `1.0` | time constant of the observation's leaky error integral (s; in [0.001, 1000]). |
    | `sigma_pos` | (float, float) | `(0.001, 0.01)` | narrow and wide position widths of the tracking reward (m; in [1e-6, 10]). |
    | `sigma_phi` | (float, float) | `(0.002, 0.02)` | narrow and wide orientation widths of the tracking reward (rad; in [1e-6, 10]). |
    | `tension_weight` | float | `1.0` | weight of the tension-floor penalty P = Σ relu(τ_min − τᵢ)/τ_min (in [0, 1e6]). |
    | `smooth_weight` | float | `0.01` | weight of the action-change penalty, the squared change of the action (with `action_filter_time`, of the filtered command) (in [0, 1e6]). |
    | `chatter_weight` | float | `0.0` | weight of the chattering penalty C, the mean over the step's control ticks of the motor torques' variation (MODEL.md §10's `chattering` over one step) (1/(N·m); in [0, 1e6]). |
    | `action_weight` | float | `0.0` | weight of the action-magnitude penalty, the squared command in force (see Rewards) (in [0, 1e6]). |
    | `slack_weight` | float | `0.0` | weight of the slack penalty S, the share of the step's physics steps with a slack cable (τᵢ ≤ 0; 1 for a diverged step) (in [0, 1e6]). |
    | `reward_relative_to_base` | bool | `False` | reward a step by what the action gains on the base controller alone: the reward less that of a shadow robot on the same episode (the same draws, sensor noise and disturbances) that the base controller steps with a zero action (see Rewards); the optimum is unchanged, the reward's variance from the episode's draws goes; about doubles a step's cost; needs a base controller. |
    | `tension_min` | float | `5.0` | the base controller's planning floor τ_min: the slackest cable's planned tension (MODEL.md §7), below `tension_max`; also the floor of P and of `slack_fraction` (N; in [0.001, 1e6)). |
    | `tension_max` | float | `60.0` | the tension distribution's upper bound τ_max (the KNTU robot's cable force limit by default; MODEL.md §7), above `tension_min`; the observation's tensions are scaled about τ_max/2 (`decode_observation` takes it); `torque_scale` does not follow it (N; in (0.001, 1e6]). |
    | `pretension` | float | `0.0` | pretension action, at most `tension_max` − `tension_min`: > 0 adds an action entry a_p that raises the planning floor by `pretension`·max(a_p, 0) (see Action Space; like the residual, a_p is integrated under `"residual_rate"` and filtered with `action_filter_time`); `"residual"` and `"residual_rate"` only (N; in [0, 1e6]). |
    | `tension_feedback_gain` | float | `0.0` | gain g of the base controller's tension feedback: the floor rises at g·(τ_min − min τ) while a tension is below it (the plant's tensions at the control tick's start, as a load cell without noise or delay would read them: `tension_noise` and `measurement_delay` are the observation's and the pose sensor's); 0 turns it off; not with `base="none"` under a torque action (nothing plans tensions there) (1/s; in [0, 1e4]). |
    | `tension_feedback_time` | float | `0.5` | decay time of the tension feedback's floor raise (s; in (0, 1000]). |
    | `observer_bandwidth` | float | `0.0` | bandwidth ω of the base controller's extended-state observer, which estimates the lumped task-space disturbance from the measured velocity and cancels it (ADRC; docs/hard_classical.md); 0 turns it off; at most 0.5/`control_dt`; needs a base controller (rad/s; in [0, 1e4]). |
    | `observer_delay` | float | `0.0` | the measurement delay the observer assumes, rounded to control ticks: it is driven by the command of that long ago and predicts the state forward to now; needs `observer_bandwidth` > 0 (s; in [0, 0.05]). |
    | `observer_delay_action` | float | `0.0` | observer delay action: > 0 adds an action entry a_d that sets the delay the observer assumes to `observer_delay` + this·a_d (at least 0, rounded to control ticks) from the step on, so that a policy can identify the sensors' delay (see Action Space; like the residual, a_d is integrated under `"residual_rate"` and filtered with `action_filter_time`); needs `observer_bandwidth` > 0; `"residual"` and `"residual_rate"` only (s; in [0, 0.05]). |
    | `observer_delay_dither` | float | `0.0` | amplitude of a dither the base controller adds to its x and y command (a random ±1 telegraph per axis, redrawn with probability 1/3 per control tick), from whose response the observer identifies the sensors' delay and assumes it from 0.5 s on (the first lag at which the measured velocity responds, up to 10 ms; `cablegym_core::identify`, docs/hard_classical.md); 0 turns it off; needs `observer_bandwidth` > 0 and `control_dt` ≥ 0.25 ms; not with `observer_delay_action` (m/s²; in [0, 1]). |
    | `observer_delay_confidence` | float | `0.0` | the least t-statistic of the identifier's largest response at which it reads the delay (the response over its standard error from the regression's residual); below it the observer keeps the delay it assumes, so that velocity noise that buries the dither's response leaves `observer_delay` in force; 0 reads any onset; needs `observer_delay_dither` > 0 (in [0, 1000]). |
    | `observer_bandwidth_heavy` | float | `0.0` | schedule the observer's bandwidth on the platform's mass, estimated from its vertical disturbance estimate: `observer_bandwidth` up to the lighter of `observer_schedule_masses`, this from the heavier on, linear in between (the elastic cables bound the bandwidth of a light platform, not of a heavy one; docs/hard_classical.md); 0 keeps `observer_bandwidth` throughout; otherwise at least `observer_bandwidth` and at most 0.5/`control_dt` (rad/s; in [0, 1e4]). |
    | `observer_schedule_masses` | (float, float) | `(2.0, 2.5)` | the estimated masses between which `observer_bandwidth_heavy`'s schedule rises from `observer_bandwidth` to it, the first less than the second (kg; in (0, 100]). |
    | `observer_mass_adaptation` | float | `0.0` | time constant with which the mass the base controller plans its tensions on follows the platform's mass, estimated from the observer's vertical disturbance estimate (as for `observer_bandwidth_heavy`), from `observer_adapted_mass_min` up to 3× the nominal mass: the loop's gain then stays the nominal design's on a platform lighter or heavier than the nominal (docs/hard_classical.md); 0 plans on the nominal mass throughout; needs `observer_bandwidth` > 0 (s; in [0, 100]). |
    | `observer_adapted_mass_min` | float | `0.25` | the lightest mass `observer_mass_adaptation` plans on, at most 3× `nominal_mass` (the default is a tenth of the nominal 2.5 kg; 2.5 keeps a light platform's loop gain above the design's and adapts to heavy platforms only); needs `observer_mass_adaptation` > 0 (kg; in [0.1, 3000]). |
    | `friction_compensation` | float | `0.0` | Coulomb friction Ĉ the base controller's model gives each drum, fed forward in its torques as Ĉ·tanh(q̇/0.01 rad/s), the drums' speeds q̇ taken from the velocity the law sees (the observer's prediction, or the measured one); 0 leaves it out; not with `base="none"` under a torque action (nothing plans torques there) (N·m; in [0, 10]). |
    | `observer_ignores_residual` | bool | `False` | drive the observer with the law's command alone, so that it counts the residual as part of the disturbance: the residual's steady part is cancelled with the disturbance and its changes act (for about 2/ω), so a residual that steps when the disturbance steps (the drums' friction reversing) cancels the step without the observer's lag; needs `observer_bandwidth` > 0. |
    | `terminate_on_slack` | bool | `False` | end the episode when a cable goes slack (τᵢ ≤ 0 at a physics step). |
    | `observe_base_command` | bool | `False` | append the base controller's own command to the observation (see Observation Space); needs a base controller. |
    | `observe_delay_evidence` | bool | `False` | append the sensors' delay that the observer's estimate implies, in a high and a low band, to the observation (see Observation Space); needs `observer_bandwidth` > 0. |
    | `history_length` | int | `0` | k: append the last k steps' tracking errors and applied commands (the error and previous-action blocks of the k observations before this one), oldest first, zeros before the episode's start (see Observation Space) (steps; in [0, 32]). |
    | `workspace` | float or 3 floats | `(0.6, 0.7, 0.6)` | half-widths in x, y, φ of the box beyond which the episode ends (the pose is checked at the end of each agent step) (m, m, rad; > 0). |
    | `metrics_window_start` | float | `1.0` | start of the tracking window of `episode_metrics` (`rmse_pos_mm`, `rmse_phi_mrad`, `max_err_pos_mm`); an episode that ends before it has them over all its steps (s; finite). |
    | `cable_stiffness` | float or (float, float) | `100000.0` | `plant="elastic"`: cable axial stiffness EA (N; in [100, 1e10]; (lo, hi): drawn per episode). |
    | `cable_damping` | float | `50.0` | `plant="elastic"`: cable damping (damping ratio 0.21 of the 95 Hz drum mode; below about 0.2 the 1 kHz SMC destabilises it) (N·s/m; in [0, 1e6]). |
    | `coulomb_friction` | float or (float, float) | `0.0` | true Coulomb motor friction (N·m; in [0, 10]; (lo, hi): drawn per episode). |
    | `anchor_error` | float | `0.0` | half-width of the true anchors' uniform position error per coordinate; the controller keeps the nominal ones (m; in [0, 0.05]; per episode). |
    | `measurement_delay` | float or (float, float) | `0.0` | delay of the measured pose and velocity (the base controller's and the observation's), rounded to control ticks; the observed tensions are not delayed (s; in [0, 0.05]; (lo, hi): drawn per episode). |
    | `torque_limit` | float | `inf` | largest motor torque magnitude (inf: unlimited) (N·m; in (0, ∞]). |
    | `torque_rate_limit` | float | `inf` | largest motor torque rate (inf: unlimited), from an episode's second control tick on (the first tick's command is the motors' starting torque) (N·m/s; in (0, ∞]). |
    | `disturbance` | str | `"none"` | external wrench profile: `"none"`, `"step"`, `"impulse"` or `"sinusoid"`; the wrench at each control tick's start is held over the tick (as the payload change takes effect at the first tick from `payload_time` on). |
    | `disturbance_wrench` | float or 3 floats | `(0.0, 0.0, 0.0)` | disturbance amplitude (F_x, F_y, M_z) (N, N, N·m; in [-1e4, 1e4]). |
    | `disturbance_time` | float or (float, float) | `1.0` | start of the disturbance (s; in [0, 1e6]; (lo, hi): drawn per episode). |
    | `disturbance_duration` | float | `0.1` | length of an impulse disturbance, at least `control_dt` for `disturbance="impulse"`: it acts over the control ticks that start within it (s; in (0, 1e6]). |
    | `disturbance_frequency` | float | `1.0` | frequency of a sinusoidal disturbance, below half the control rate, 0.5/`control_dt`, for `disturbance="sinusoid"` (the wrench is held over each control tick) (Hz; in (0, 1000]). |
    | `payload_change` | float or (float, float) | `0.0` | change of the true mass during the episode (a load picked up > 0 or dropped < 0), leaving the mass in [0.1, 1000] kg (kg; in [-1000, 1000]; (lo, hi): drawn per episode). |
    | `payload_time` | float or (float, float) | `(2.0, 8.0)` | time of the payload change (s; in [0, 1e6]; (lo, hi): drawn per episode). |
    | `randomize` | str | `"none"` | domain-randomization preset, filling only the options not passed (an explicit value wins, even the default one): `"none"`, `"seed"` (mass in (1.5, 3.5) kg) or `"full"` (the imperfections above, less velocity noise, motor limits and start offsets) or `"hard"` (elastic cables, larger ranges, motor limits); see `cablegym.config.RANDOMIZE_PRESETS`. |
    | `render_mode` | str or None | `None` | `"rgb_array"` (`render()` returns the frame) or `"human"` (a matplotlib window; without a display it warns once and draws nothing). |

    ## Version History
    * v0: the current version (unreleased).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 100}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        check_option_names(kwargs, "CableRobotEnv.__init__")
        kwargs = own_options(kwargs)
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(
                f"render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}"
            )
        EzPickle.__init__(self, render_mode=render_mode, **kwargs)
        self._kwargs = resolve_aliases(kwargs, stacklevel=2)
        self._options = env_options(**self._kwargs)
        self._env_core = new_core(1, None, 1, self._options)
        # The core of the current episode: the env's own, or one built for reset's options
        # (`_episode_options`, None for the env's own).
        self._core = self._env_core
        self._episode_options: dict[str, Any] | None = None
        self.metadata = {**self.metadata, "render_fps": 1.0 / self._options["agent_dt"]}
        self.observation_space, self.action_space = single_spaces(self._core)
        self.render_mode = render_mode
        self._renderer: CableRobotRenderer | None = None
        self._path: np.ndarray | None = None
        # Whether "human" frames can be shown: unknown until the first one.
        self._shows_human: bool | None = None
        self._rows = new_info_rows(1)
        # Scratch outputs of the core's step (final obs, reward, flags), read into fresh values.
        self._out = (
            np.empty((1, self._core.obs_dim), dtype=np.float32),
            np.empty(1, dtype=np.float32),
            np.empty(1, dtype=bool),
            np.empty(1, dtype=bool),
        )
        self._done = False

    def __deepcopy__(self, memo: dict[int, Any]) -> CableRobotEnv:
        """An exact copy: the same episode, state, draws and random streams, so that the copy
        steps (and resets) on exactly as the original would. (Pickling rebuilds the env from its
        arguments instead: `EzPickle`.)"""
        other = type(self)(render_mode=self.render_mode, **self._kwargs)
        other._env_core.restore(self._env_core.snapshot())
        if self._episode_options is not None:
            other._core = new_core(1, None, 1, self._episode_options)
            other._core.restore(self._core.snapshot())
            other._episode_options = copy.deepcopy(self._episode_options, memo)
        other._rows = self._rows.copy()
        other._done = self._done
        # Gymnasium's generators: the env's own and the spaces' (`action_space.sample`).
        other._np_random = copy.deepcopy(self._np_random, memo)
        other._np_random_seed = self._np_random_seed
        other.action_space = copy.deepcopy(self.action_space, memo)
        other.observation_space = copy.deepcopy(self.observation_space, memo)
        other.spec = copy.deepcopy(self.spec, memo)
        return other

    def __getstate__(self) -> dict[str, Any]:
        # EzPickle's constructor arguments, and the spec that gym.make set after construction.
        return {**EzPickle.__getstate__(self), "spec": self.spec}

    def __setstate__(self, state: dict[str, Any]) -> None:
        state = dict(state)
        spec = state.pop("spec", None)
        EzPickle.__setstate__(self, state)
        self.spec = spec

    @property
    def core(self) -> Any:
        """The underlying `cablegym._core.BatchCore` (one robot) of the current episode."""
        return self._core

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; ``options`` may override options of `RESET_OPTIONS` for it alone.

        ``reset(seed=s, options={"mass": 3.0})`` starts the episode that
        ``CableRobotEnv(**kwargs, mass=3.0).reset(seed=s)`` would, and ``options={"init_pose":
        (x, y, phi)}`` the episode that starts at rest there. A number ``mass`` and
        ``init_pose`` replace the episode's draws on the env's own core, so without a seed the
        episode continues the env's stream; any other key builds a one-robot core for the
        episode, seeded with ``seed`` or, without one, from the env's ``np_random``. The next
        reset without options returns to the env's own options, continuing its stream (which a
        ``seed`` restarts either way, so that the resets after a seeded one depend on its seed
        alone). A NaN
        ``mass`` or ``init_pose`` raises `cablegym.InvalidParameterError`, as in the
        constructor. ``seed`` is an integer (a numpy one too, not a bool) in [0, 2**64) or None,
        as for `cablegym.CableRobotVectorEnv`.
        """
        # Checked before Gymnasium's reset reseeds np_random, so that a refused seed or option
        # changes nothing (and an np.int64 seed, which Gymnasium refuses, is taken as the vector
        # env takes it).
        if seed is not None:
            seed = draw_seed(seed)
        options = check_reset_options(options)
        init_pose = options.pop("init_pose", None)
        pose = None if init_pose is None else pose_rows("init_pose", init_pose, 1)
        mass: Any = options.get("mass")
        mass_only = set(options) == {"mass"} and _is_number(mass)
        # The core reads NaN in a mass or a pose row as "keep the draw" (the vector env's
        # per-sub-env escape); a single env keeps its draw without the key, so NaN is a mistake.
        if mass_only and math.isnan(mass):
            raise _core.InvalidParameterError(f"invalid mass = NaN: expected {_MASS_VALID}")
        if pose is not None and np.isnan(pose).any():
            raise _core.InvalidParameterError(
                f"invalid init_pose = {init_pose!r}: expected a finite pose (x, y, phi) inside "
                "the workspace"
            )
        episode = None if mass_only else episode_options(self._kwargs, options)
        if episode is not None:
            _core.validate_config(episode)
        # The core checks a pose against the workspace as it resets: should it refuse one,
        # np_random is put back as it was (the cores reset nothing they refuse).
        generator, generator_seed = self._np_random, self._np_random_seed
        state = None if generator is None else generator.bit_generator.state
        try:
            core, obs, rows = self._start_episode(seed, episode, mass if mass_only else None, pose)
        except Exception:
            self._np_random, self._np_random_seed = generator, generator_seed
            if generator is not None:
                generator.bit_generator.state = state
            raise
        self._core, self._rows, self._episode_options = core, rows, episode
        self._path = None
        self._done = False
        if self.render_mode == "human":
            self.render()
        return obs[0], single_info(self._rows[0])

    def _start_episode(
        self,
        seed: int | None,
        episode: dict[str, Any] | None,
        mass: float | None,
        pose: np.ndarray | None,
    ) -> tuple[Any, np.ndarray, np.ndarray]:
        """Reseed np_random and reset the core of the episode (the env's own, or one built for
        ``episode``'s options): (its core, its first observation, its info rows)."""
        super().reset(seed=seed)
        obs = np.zeros((1, self._core.obs_dim), dtype=np.float32)
        rows = new_info_rows(1)
        if episode is None:
            core = self._env_core
            masses = None if mass is None else np.array([mass], dtype=np.float64)
            core.reset(obs, rows, seeds=seed_array(seed, 1), mass=masses, init_pose=pose)
        else:
            episode_seed = int(self.np_random.integers(2**63)) if seed is None else seed
            core = new_core(1, episode_seed, 1, episode)
            core.reset(obs, rows, seeds=seed_array(episode_seed, 1), init_pose=pose)
            if seed is not None:
                # The env's own stream restarts from the seed too (once the episode's core has
                # taken its options and pose), so that the unseeded resets after this one are
                # fixed by the seed alone, Gymnasium's rule.
                self._env_core.reset(
                    np.zeros_like(obs), new_info_rows(1), seeds=seed_array(seed, 1)
                )
        return core, obs, rows

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._done:
            raise RuntimeError(
                "step() after the episode ended (terminated or truncated): call reset() first"
            )
        a = validate_action(action, self.action_space.shape)[None, :]
        obs = np.empty((1, self._core.obs_dim), dtype=np.float32)
        out = self._out
        self._core.step(a, "disabled", obs, out[0], out[1], out[2], out[3], self._rows)
        info = single_info(self._rows[0])
        terminated, truncated = bool(out[2][0]), bool(out[3][0])
        if terminated or truncated:
            info["episode_metrics"] = self._core.episode_metrics(0)
            self._done = True
        if self.render_mode == "human":
            self.render()
        return obs[0], float(out[1][0]), terminated, truncated, info

    def episode_metrics(self) -> dict[str, float] | None:
        """MODEL.md §10 metrics of the last finished episode (None before one ends)."""
        return self._core.episode_metrics(0)

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        if self.render_mode == "human" and not self._can_show():
            return None
        from cablegym.rendering import draw_robot, reference_path, robot_renderer

        if self._renderer is None:
            self._renderer = robot_renderer(self._env_core.config)
        if self._path is None:  # the episode's, drawn at every frame
            self._path = reference_path(self._core, 0, self._options["episode_time"])
        tension = decode_info(self._rows)["tension"][0]
        frame = draw_robot(self._renderer, self._core, 0, tension, self._path)
        if self.render_mode == "human":
            self._renderer.show(frame, self.metadata["render_fps"])
            return None
        return frame

    def _can_show(self) -> bool:
        """Whether "human" frames can be shown; the first time they cannot, a warning says so
        (a frame costs milliseconds to draw, for nothing, on a machine without a display)."""
        if self._shows_human is None:
            from cablegym.rendering import display_backend

            self._shows_human = display_backend() is not None
            if not self._shows_human:
                import matplotlib

                gym.logger.warn(
                    f"render_mode='human' shows nothing: matplotlib's backend "
                    f"{matplotlib.get_backend()!r} has no display (no frame is drawn); use "
                    "render_mode='rgb_array' for the frames"
                )
        return self._shows_human

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

"""The classical controllers as policies: a zero residual over a base controller run in Rust.

Each baseline is usable wherever an SB3 model is (``predict``) and carries the env options that
select its controller (``env_kwargs``): the controller itself runs inside the environment, at
1 kHz, as the base under the (here always zero) residual action.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from cablegym._core import validate_config
from cablegym.config import OPTION_DEFAULTS, env_options

RESIDUAL_DIM = 3


class Policy(Protocol):
    """What evaluation needs of a policy: a name, its env options and SB3's ``predict``, which
    returns the actions and the policy's state (None but for a recurrent policy): the caller
    passes it back with the next observation, with ``episode_start`` true where an episode has
    just begun."""

    name: str
    env_kwargs: dict[str, Any]

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...


class ZeroResidual:
    """A zero residual acceleration over the base controller ``base``."""

    def __init__(self, name: str, base: str, description: str) -> None:
        self.name = name
        self.description = description
        self.env_kwargs: dict[str, Any] = {"base": base, "action": "residual"}
        self.residual = np.zeros(RESIDUAL_DIM, dtype=np.float32)

    def predict(
        self,
        obs: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """``residual`` once per observation row: shape ``obs.shape[:-1] + (3,)``."""
        obs = np.asarray(obs)
        return np.broadcast_to(self.residual, (*obs.shape[:-1], RESIDUAL_DIM)).copy(), None


class ConstantResidual(ZeroResidual):
    """A constant residual acceleration over the base controller ``base``: ``residual`` in
    m/s², m/s², rad/s² (each in [-1, 1]), held for the whole episode.

    Not a controller anyone should use; it shows how a base controller's metrics move under a
    fixed offset of its command (with no variation of the residual itself).
    """

    def __init__(self, base: str, residual: tuple[float, ...]) -> None:
        if base not in BASELINES:
            raise ValueError(f"const: base must be one of {', '.join(BASELINES)}, got {base!r}")
        if len(residual) != RESIDUAL_DIM or not all(np.isfinite(residual)):
            raise ValueError(f"const: residual must be 3 finite numbers, got {residual!r}")
        if max(abs(r) for r in residual) > 1.0:
            raise ValueError(f"const: residual components must lie in [-1, 1], got {residual!r}")
        super().__init__(
            f"const:{base}:" + "/".join(f"{r:g}" for r in residual),
            base,
            f"{base} with a constant residual {residual} m/s², m/s², rad/s²",
        )
        # A unit scale, so that the action is the residual in m/s² and rad/s².
        self.env_kwargs["residual_scale"] = 1.0
        self.residual = np.asarray(residual, dtype=np.float32)

    @classmethod
    def parse(cls, spec: str) -> ConstantResidual:
        """``const:BASE:AX/AY/APHI`` (e.g. ``const:smc_integral:0/-0.3/0``)."""
        parts = spec.split(":")
        if len(parts) != 3 or parts[0] != "const":
            raise ValueError(f"a constant residual is const:BASE:AX/AY/APHI, got {spec!r}")
        try:
            residual = tuple(float(v) for v in parts[2].split("/"))
        except ValueError:
            raise ValueError(
                f"const: residual must be three numbers AX/AY/APHI, got {parts[2]!r}"
            ) from None
        return cls(parts[1], residual)


class IntegralSmc(ZeroResidual):
    """The integral SMC with another integral gain ``gain`` (Λ_I, 1/s², for x, y and φ), for
    tuning it: ``smc_integral:KI``. The plain ``smc_integral`` keeps the env's default gain.
    Raises the env's InvalidParameterError (a ValueError) for a gain out of its range.
    """

    def __init__(self, gain: float) -> None:
        super().__init__(
            f"smc_integral:{gain:g}",
            "smc_integral",
            f"SMC with an integral sliding surface, Λ_I = {gain:g} 1/s²",
        )
        self.gain = gain
        self.env_kwargs["integral_gain"] = gain
        # The Rust config holds the valid range: checking it here gives the error when the policy
        # is named, rather than at the first evaluation.
        validate_config(env_options(**self.env_kwargs))

    @classmethod
    def parse(cls, spec: str) -> IntegralSmc:
        """``smc_integral:KI`` (e.g. ``smc_integral:16``)."""
        prefix, _, gain = spec.partition(":")
        if prefix != "smc_integral":
            raise ValueError(f"an integral SMC with another gain is smc_integral:KI, got {spec!r}")
        try:
            value = float(gain)
        except ValueError:
            raise ValueError(f"smc_integral: gain must be a number, got {gain!r}") from None
        return cls(value)


class TensionAwareSmc(ZeroResidual):
    """The integral SMC with a tension-aware distribution, for tuning and as a baseline:
    ``smc_integral_floor:T`` plans the slackest cable at ``T`` N (``tension_min``) instead of
    5 N; ``smc_integral_tfb:G`` keeps the 5 N floor and raises it by tension feedback from the
    measured tensions with gain ``G`` 1/s (``tension_feedback_gain``, decay 0.5 s).
    Raises the env's InvalidParameterError (a ValueError) for a value out of its range.
    """

    KINDS = {
        "smc_integral_floor": ("tension_min", "planning floor {v:g} N"),
        "smc_integral_tfb": ("tension_feedback_gain", "tension feedback, gain {v:g} 1/s"),
    }

    def __init__(self, kind: str, value: float, name: str | None = None) -> None:
        if kind not in self.KINDS:
            raise ValueError(f"a tension-aware SMC is one of {', '.join(self.KINDS)}, got {kind!r}")
        option, text = self.KINDS[kind]
        super().__init__(
            name or f"{kind}:{value:g}",
            "smc_integral",
            "SMC with an integral sliding surface, " + text.format(v=value),
        )
        self.env_kwargs[option] = float(value)
        validate_config(env_options(**self.env_kwargs))

    @classmethod
    def parse(cls, spec: str) -> TensionAwareSmc:
        """``smc_integral_floor:T`` or ``smc_integral_tfb:G``."""
        kind, _, value = spec.partition(":")
        try:
            number = float(value)
        except ValueError:
            raise ValueError(f"{kind}: the value must be a number, got {value!r}") from None
        return cls(kind, number)


class ObserverSmc(ZeroResidual):
    """The boundary-layer SMC with an extended-state observer (ADRC; docs/hard_classical.md), for
    tuning and as a baseline: ``smc_eso:W/PHI/D`` has observer bandwidth ``W`` rad/s
    (``observer_bandwidth``), boundary layer ``PHI`` m/s, m/s, rad/s (``boundary_layer``) and
    assumed measurement delay ``D`` ms (``observer_delay``). ``smc_eso:W/PHI/D/L/C`` steepens
    the law in x and φ, the axes gravity does not load: there the sliding-surface slope is ``L``
    1/s (``sliding_slope``; default 5) and the switching gain and the boundary layer are ``C``
    times their three-field values (``switching_gain`` C·2 m/s² and C·2 rad/s², seed eq. (36)'s
    times C; ``boundary_layer`` C·PHI), so the loop gain K/Φ inside the layer stays that of the
    three-field law and the approach speed K/Λ is (C/L)/(1/5) times its 0.4 m/s; y keeps the
    three-field law. ``smc_eso:W/PHI/D/L/C/F`` also feeds forward a Coulomb friction of ``F``
    N·m per drum in the torques (``friction_compensation``), and ``smc_eso:W/PHI/D/L/C/F/T``
    plans its tensions above a floor of ``T`` N (``tension_min``; default 5). ``W`` written
    ``W0-W1@M0-M1`` (e.g. ``smc_eso:80-240@2-2.5/0.1/3``) schedules the bandwidth on the
    estimated mass: ``W0`` rad/s up to ``M0`` kg, ``W1`` from ``M1`` kg on, linear between
    (``observer_bandwidth_heavy``, ``observer_schedule_masses``). ``D`` written ``D~A`` (e.g.
    ``smc_eso:80/0.1/3~0.05``) assumes ``D`` ms until the observer identifies the sensors' delay
    under a dither of ``A`` m/s² (``observer_delay_dither``), then that. ``W`` ending in ``+T``
    (e.g. ``smc_eso:160-320@1.6-2+0.1/0.1/3``) plans the tensions on the mass the observer
    estimates, followed with a time constant of ``T`` s (``observer_mass_adaptation``), instead
    of the nominal mass, and ``+T^M`` (e.g. ``smc_eso:80+0.1^2.5/0.1/3``) plans on no mass below
    ``M`` kg (``observer_adapted_mass_min``; default 0.25). Raises the env's
    InvalidParameterError (a ValueError) for a value out of its range.
    """

    PREFIX = "smc_eso"

    def __init__(
        self,
        bandwidth: float,
        boundary: float,
        delay_ms: float,
        slope: float | None = None,
        gain_scale: float | None = None,
        friction: float | None = None,
        floor: float | None = None,
        name: str | None = None,
        schedule: tuple[float, float, float] | None = None,
        dither: float | None = None,
        mass_adaptation: float | None = None,
        adapted_mass_min: float | None = None,
    ) -> None:
        if floor is not None and friction is None:
            friction = 0.0
        steep = slope is not None or gain_scale is not None or friction is not None
        # The boundary-layer law's own slope and switching gain (the env's defaults, MODEL.md §8).
        kx, ky, kphi = OPTION_DEFAULTS["switching_gain"]
        default_slope = OPTION_DEFAULTS["sliding_slope"][1]
        slope = default_slope if slope is None else slope
        c = 1.0 if gain_scale is None else gain_scale
        w = f"{bandwidth:g}"
        if schedule is not None:
            w += "-{:g}@{:g}-{:g}".format(*schedule)
        if mass_adaptation is not None:
            w += f"+{mass_adaptation:g}"
            if adapted_mass_min is not None:
                w += f"^{adapted_mass_min:g}"
        numbers = [boundary, delay_ms] + ([slope, c] if steep else [])
        numbers += ([] if friction is None else [friction]) + ([] if floor is None else [floor])
        fields = [w] + [f"{v:g}" for v in numbers]
        if dither is not None:
            fields[2] += f"~{dither:g}"
        bandwidth_text = (
            f"{bandwidth:g} rad/s"
            if schedule is None
            else f"{bandwidth:g} rad/s up to an estimated {schedule[1]:g} kg, rising to "
            f"{schedule[0]:g} rad/s at {schedule[2]:g} kg"
        )
        super().__init__(
            name or f"{self.PREFIX}:{'/'.join(fields)}",
            "smc",
            f"SMC (boundary layer {boundary:g}) with an extended-state observer of bandwidth "
            f"{bandwidth_text} assuming {delay_ms:g} ms of measurement delay"
            + (
                ""
                if dither is None
                else f" until it identifies the delay under a dither of {dither:g} m/s²"
            )
            + (
                ""
                if mass_adaptation is None
                else f", planning on the mass it estimates (time constant {mass_adaptation:g} s"
                + ("" if adapted_mass_min is None else f", at least {adapted_mass_min:g} kg")
                + ")"
            ),
        )
        self.env_kwargs.update(
            observer_bandwidth=float(bandwidth),
            boundary_layer=float(boundary),
            observer_delay=float(delay_ms) / 1000.0,
        )
        if dither is not None:
            self.env_kwargs.update(observer_delay_dither=float(dither))
        if mass_adaptation is not None:
            self.env_kwargs.update(observer_mass_adaptation=float(mass_adaptation))
        if adapted_mass_min is not None:
            self.env_kwargs.update(observer_adapted_mass_min=float(adapted_mass_min))
        if schedule is not None:
            heavy, light_mass, heavy_mass = (float(v) for v in schedule)
            self.env_kwargs.update(
                observer_bandwidth_heavy=heavy, observer_schedule_masses=(light_mass, heavy_mass)
            )
        if steep:
            self.env_kwargs.update(
                sliding_slope=(float(slope), default_slope, float(slope)),
                switching_gain=(c * kx, ky, c * kphi),
                boundary_layer=(c * boundary, float(boundary), c * boundary),
            )
            self.description += (
                f", in x and φ surface slope {slope:g} 1/s and {c:g}× the switching gain "
                "and boundary layer"
            )
        if friction is not None:
            self.env_kwargs.update(friction_compensation=float(friction))
            self.description += f", feeding forward {friction:g} N·m of Coulomb friction per drum"
        if floor is not None:
            self.env_kwargs.update(tension_min=float(floor))
            self.description += f", tensions planned above {floor:g} N"
        validate_config(env_options(**self.env_kwargs))

    @classmethod
    def parse(cls, spec: str) -> ObserverSmc:
        """``smc_eso:W/PHI/D`` (e.g. ``smc_eso:80/0.1/3.5``), ``smc_eso:W/PHI/D/L/C``,
        ``smc_eso:W/PHI/D/L/C/F`` or ``smc_eso:W/PHI/D/L/C/F/T``; ``W`` may be a schedule
        ``W0-W1@M0-M1`` (e.g. ``smc_eso:80-240@2-2.5/0.1/3``), either followed by ``+T`` or
        ``+T^M``, a mass adaptation (e.g. ``smc_eso:80+0.1^2.5/0.1/3``), and ``D`` a delay
        identified under a dither ``D~A`` (e.g. ``smc_eso:80/0.1/3~0.05``)."""
        prefix, _, values = spec.partition(":")
        parts = values.split("/")
        if prefix != cls.PREFIX or len(parts) not in (3, 5, 6, 7):
            raise ValueError(
                "an observer SMC is smc_eso:W/PHI/D, smc_eso:W/PHI/D/L/C, "
                f"smc_eso:W/PHI/D/L/C/F or smc_eso:W/PHI/D/L/C/F/T, got {spec!r}"
            )
        try:
            parts[0], plus, adaptation = parts[0].partition("+")
            lag, caret, lightest = adaptation.partition("^")
            mass_adaptation = float(lag) if plus else None
            adapted_mass_min = float(lightest) if caret else None
            bands, at, masses = parts[0].partition("@")
            if at:
                (w0, w1), (m0, m1) = bands.split("-"), masses.split("-")
                schedule: tuple[float, float, float] | None = (float(w1), float(m0), float(m1))
                parts[0] = w0
            else:
                schedule = None
            parts[2], tilde, amplitude = parts[2].partition("~")
            dither = float(amplitude) if tilde else None
            numbers = [float(v) for v in parts]
        except ValueError:
            raise ValueError(
                "smc_eso: the fields must be numbers, W a number or a schedule W0-W1@M0-M1, "
                "either followed by a mass adaptation +T or +T^M, D a number or a delay identified "
                f"under a dither D~A, got {values!r}"
            ) from None
        return cls(
            *numbers,
            schedule=schedule,
            dither=dither,
            mass_adaptation=mass_adaptation,
            adapted_mass_min=adapted_mass_min,
        )


# The tension-aware baselines' values, chosen by `agents.tune_tension`'s validation rule
# (docs/tension.md has the table and the command).
FLOOR_TENSION_MIN = 12.5
FEEDBACK_GAIN = 500.0
# The observer SMC's bandwidth (rad/s), boundary layer (m/s, rad/s) and assumed delay (ms),
# chosen by `agents.tune_observer`'s validation rule (docs/observer_tuning.md).
OBSERVER = (80.0, 0.1, 3.5)
# The observer SMC steepened in x and φ for the realistic plant (smc_eso:W/PHI/D/L/C), chosen on
# validation episodes of the tension target's cells by agents.tune_observer's rule: no
# slack episode in any cell, then the least geometric-mean rmse_pos_mm (docs/tension.md).
OBSERVER_STEEP = (120.0, 0.05, 1.0, 10.0, 2.0)
# The observer SMC steepened in x and φ for the hard benchmark, chosen by the same rule on its
# validation cells (docs/hard_classical.md).
OBSERVER_STEEP_HARD = (80.0, 0.1, 3.5, 20.0, 4.0)
# That controller feeding forward the drums' Coulomb friction (N·m per drum) with its tensions
# planned above a floor (N), chosen by the same rule on the same cells (docs/hard_classical.md).
OBSERVER_FRICTION_HARD = (*OBSERVER_STEEP_HARD, 0.025, 6.0)
# The same assuming a delay of 3 ms, one control tick less than 3.5 ms rounds to, chosen by the
# same rule on the same cells among 2, 3 and 3.5 ms (docs/hard_classical.md).
OBSERVER_HARD = (*OBSERVER_FRICTION_HARD[:2], 3.0, *OBSERVER_FRICTION_HARD[3:])
# That controller with its observer's bandwidth scheduled on the estimated mass: 80 rad/s up to
# 1.6 kg, rising to 320 rad/s at 2 kg (heavy bandwidth, light and heavy mass), chosen by the same
# rule on the same cells among heavy bandwidths of 160-400 rad/s and ramps from 1.6-2 to 2.5-3 kg
# (docs/hard_classical.md): the strongest classical baseline there that assumes a fixed delay.
OBSERVER_SCHEDULE_HARD = (320.0, 1.6, 2.0)
# That controller identifying the sensors' delay under a dither (m/s², observer_delay_dither)
# with its tensions planned above a higher floor (N), chosen by the same rule on the same cells
# among dithers of 0.03-0.1 m/s² and floors of 8-12 N (docs/hard_classical.md): the strongest
# classical baseline on the hard benchmark.
OBSERVER_DITHER_HARD = 0.05
OBSERVER_ID_HARD = (*OBSERVER_HARD[:-1], 12.0)

BASELINES: dict[str, ZeroResidual] = {
    p.name: p
    for p in (
        ZeroResidual("smc", "smc", "boundary-layer sliding mode control"),
        ZeroResidual("smc_sign", "smc_sign", "the seed's pure sign(S) sliding mode control"),
        ZeroResidual("pid", "pid", "robust task-space PID with gravity compensation"),
        ZeroResidual("smc_integral", "smc_integral", "SMC with an integral sliding surface"),
        TensionAwareSmc("smc_integral_floor", FLOOR_TENSION_MIN, name="smc_integral_floor"),
        TensionAwareSmc("smc_integral_tfb", FEEDBACK_GAIN, name="smc_integral_tfb"),
        ObserverSmc(*OBSERVER, name="smc_eso"),
        ObserverSmc(*OBSERVER_STEEP, name="smc_eso_steep"),
        ObserverSmc(*OBSERVER_STEEP_HARD, name="smc_eso_steep_hard"),
        ObserverSmc(*OBSERVER_FRICTION_HARD, name="smc_eso_fc_hard"),
        ObserverSmc(*OBSERVER_HARD, name="smc_eso_hard"),
        ObserverSmc(*OBSERVER_HARD, name="smc_eso_sched_hard", schedule=OBSERVER_SCHEDULE_HARD),
        ObserverSmc(
            *OBSERVER_ID_HARD,
            name="smc_eso_id_hard",
            schedule=OBSERVER_SCHEDULE_HARD,
            dither=OBSERVER_DITHER_HARD,
        ),
    )
}


def get_policy(name: str) -> ZeroResidual:
    """The baseline called ``name`` (a key of `BASELINES`)."""
    try:
        return BASELINES[name]
    except KeyError:
        raise KeyError(f"no baseline {name!r}; choose from {', '.join(BASELINES)}") from None

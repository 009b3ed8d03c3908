"""The runtime passivity layer of ``PREFIX_step_pc``: a port-energy observer and a command limiter.

Time-domain passivity (Hannaford & Ryu, IEEE TRA 18(1), 2002; Ryu, Kwon &
Hannaford, IEEE TCST 12(6), 2004) observes the energy that has flowed into
a port and, when the port has produced energy, dissipates the excess. Here the
port is the SEA's load side with the paper's sign convention Z = τ_k/(−ω_l):
the power into the actuator is τ_k·(−ω_l). The layer sees the spring torque
and the motor velocity with the sensor delay T_o and estimates the load
velocity as ω̂_l = ω_m − τ̇_k/k.

**Observer** (per sample, midpoint rule on the delayed measurements; τ̄, ω̄
the means of this and the last sample, Δτ their difference):

    ΔE = (τ̄ − τ̄_d)·(Δτ/k − T ω̄_m) = T (τ̄ − τ̄_d)(−ω̂_l),   E ← E + ΔE

With τ_d = 0 this is the port energy ∫τ_k(−ω_l)dt (its spring part
τ̄Δτ/k = Δ(τ²)/2k is exact, so no derivative is differenced into the
energy). With τ_d ≠ 0 the work of the demanded torque is not counted: the
layer observes what the *apparent impedance* exchanges, not the intended work.

**Why not a damper.** On a haptic device the passivity controller adds a
variable damper to the force it outputs. On an SEA the motor torque reaches
the spring torque only through the motor dynamics (a ~6 Hz resonance for
the Symbitron, above it τ_k/τ_m ≈ −k/(j_m ω²), i.e. 0.6 % and 180° late at
80 Hz) and through T_i + T_o; docs/passivity_layer.md tabulates that no
damper on the motor torque or on the torque reference has a positive real
part over the band where the delayed loop generates energy. What the layer
can do within one sample is to withhold the motor work that is the only
source of energy in the actuator (E_port = E_stored + ∫b_m ω_m² − ∫τ_m ω_m).

**Passivity controller.** The account ("tank") W that decides follows the
observed energy *minus the energy stored in the spring*, (τ − τ_d)²/2k,
i.e. its increments are ΔW = −T (τ̄ − τ̄_d) ω̄_m (the spring being lossless,
this is sufficient: W ≥ −ε implies E ≥ −ε). Acting on E itself would
release the controller in every half period in which a ringing environment
pushes energy back into the spring, and the controller then pumps again
(a 300 N·m limit cycle on the bench instead of a 0.7 N·m ring). W is capped at
``energy_capacity``, so that energy absorbed long ago cannot mask a later
generation. While W < 0 the command is faded toward the demanded torque,

    u_pc = τ_d + (1 − γ)(u − τ_d),   γ = min(max_attenuation, −W/energy_tolerance),

then clipped at ±τ_max; the controller's states see the torque reference
consistent with u_pc (the anti-windup of saturation). With γ = 1 the motor
torque is the feedforward τ_d, for which the SEA's port is passive about its
equilibrium (eq. 3). As in time-domain passivity control the deficit is never
forgiven: it is repaid by the actuator's own dissipation (the motor damping,
whenever the motor moves) or cleared by ``reset``. While W ≥ 0 the layer is
inactive and ``step_pc`` returns exactly what ``step`` returns.

The arithmetic of :class:`LayerState.observe` is that of the generated C,
operation by operation.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from .._validate import in_range, positive
from ..errors import InvalidParameter
from .precision import c_literal_problem

__all__ = [
    "PassivityLayer",
    "PassivityLayerDesign",
    "LayerState",
    "layer_design",
    "layer_numbers",
    "DEFAULT_VELOCITY_LIMIT",
]

#: Default range of a valid motor velocity measurement, rad/s.
DEFAULT_VELOCITY_LIMIT = 1e3


@dataclass(frozen=True)
class PassivityLayer:
    """User parameters of the runtime passivity layer.

    Attributes
    ----------
    energy_tolerance : float
        Deficit (J) over which the command is faded from u to τ_d. It should
        exceed the random walk of the sensors' energy noise
        (docs/passivity_layer.md).
    energy_capacity : float
        Largest stored credit, J: how much energy absorbed earlier the
        actuator may give back before the layer acts.
    max_attenuation : float
        Largest γ in (0, 1]: 1 lets the layer fade the command to τ_d entirely.
    velocity_limit : float
        |ω_m| above this (rad/s), NaN and ±inf are invalid inputs.
    """

    energy_tolerance: float = 1e-4
    energy_capacity: float = 1.0
    max_attenuation: float = 1.0
    velocity_limit: float = DEFAULT_VELOCITY_LIMIT

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "energy_tolerance", positive("energy_tolerance", self.energy_tolerance)
        )
        object.__setattr__(
            self, "energy_capacity", positive("energy_capacity", self.energy_capacity)
        )
        object.__setattr__(
            self,
            "max_attenuation",
            in_range("max_attenuation", self.max_attenuation, 0.0, 1.0, lo_open=True),
        )
        object.__setattr__(self, "velocity_limit", positive("velocity_limit", self.velocity_limit))

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class PassivityLayerDesign:
    """The layer's parameters and the coefficients the step (Python and C) runs.

    Attributes
    ----------
    parameters : PassivityLayer
    k : float
        Spring stiffness of the velocity estimate, N m/rad.
    period_s : float
        Sample period T, s.
    inv_k, inv_kt : float
        1/k (rad/(N m)) and 1/(k T) (rad/(N m s)).
    half_t : float
        T/2, s.
    inv_tolerance : float
        1/energy_tolerance, 1/J.
    """

    parameters: PassivityLayer
    k: float
    period_s: float
    inv_k: float
    inv_kt: float
    half_t: float
    inv_tolerance: float

    @property
    def capacity(self) -> float:
        return self.parameters.energy_capacity

    @property
    def max_attenuation(self) -> float:
        return self.parameters.max_attenuation

    @property
    def velocity_limit(self) -> float:
        return self.parameters.velocity_limit

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["parameters"] = self.parameters.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> PassivityLayerDesign:
        """The inverse of :meth:`to_dict`."""
        par = PassivityLayer(**{k: float(v) for k, v in d["parameters"].items()})
        names = ("k", "period_s", "inv_k", "inv_kt", "half_t", "inv_tolerance")
        return cls(par, *(float(d[n]) for n in names))


def layer_design(spec: Any, actuator: Any, rate_hz: float) -> PassivityLayerDesign:
    """The layer of ``spec`` (True, a PassivityLayer, a dict of its fields or a design) at a rate.

    Raises
    ------
    InvalidParameter
        ``spec`` is none of these.
    """
    if isinstance(spec, PassivityLayerDesign):
        spec = spec.parameters
    if spec is True:
        spec = PassivityLayer()
    elif isinstance(spec, dict):
        spec = PassivityLayer(**spec)
    if not isinstance(spec, PassivityLayer):
        raise InvalidParameter(
            "passivity_layer", spec, "give True, a PassivityLayer or a dict of its fields"
        )
    t = 1.0 / positive("rate_hz", rate_hz)
    k = float(actuator.k)
    design = PassivityLayerDesign(
        parameters=spec,
        k=k,
        period_s=t,
        inv_k=1.0 / k,
        inv_kt=1.0 / (k * t),
        half_t=0.5 * t,
        inv_tolerance=1.0 / spec.energy_tolerance,
    )
    for field, value, what, number in layer_numbers(design):
        problem = c_literal_problem(number, "double")
        if problem is not None:
            where = "" if what == field else f"{what} = {number:.6g} is "
            raise InvalidParameter(field, value, where + problem)
    return design


def layer_numbers(layer: PassivityLayerDesign) -> list[tuple[str, float, str, float]]:
    """The numbers of the layer the step (and the C) uses, each with the parameter it comes from.

    Rows (field, value of the field, what the number is, the number): the
    parameters the step compares with and the reciprocals and products it
    multiplies by (the tolerance only as its reciprocal) (checked against the C type in
    :func:`sea_design.export.render.check_literals`).
    """
    par = layer.parameters
    return [
        ("energy_tolerance", par.energy_tolerance, "1/energy_tolerance", layer.inv_tolerance),
        ("energy_capacity", par.energy_capacity, "energy_capacity", par.energy_capacity),
        ("max_attenuation", par.max_attenuation, "max_attenuation", par.max_attenuation),
        ("velocity_limit", par.velocity_limit, "velocity_limit", par.velocity_limit),
        ("k", layer.k, "1/k", layer.inv_k),
        ("k", layer.k, "1/(k T)", layer.inv_kt),
        ("rate_hz", 1.0 / layer.period_s, "T/2", layer.half_t),
    ]


class LayerState:
    """State of the layer (observer, tank, last samples), in the scalar type ``real``.

    Parameters
    ----------
    layer : PassivityLayerDesign
    real : callable
        ``float`` or ``numpy.float32`` (the C type of the export).
    """

    def __init__(self, layer: PassivityLayerDesign, real: Any = float) -> None:
        r = real
        self.r = r
        self.c_inv_k, self.c_inv_kt, self.c_half_t = (
            r(layer.inv_k),
            r(layer.inv_kt),
            r(layer.half_t),
        )
        self.c_inv_tol, self.c_cap = r(layer.inv_tolerance), r(layer.capacity)
        self.c_gmax = r(layer.max_attenuation)
        self.half, self.zero = r(0.5), r(0.0)
        self.reset()

    def reset(self) -> None:
        z = self.zero
        self.energy = self.tank = z
        self.y = self.w = self.td = z
        self.attenuation = self.omega_load = z
        self.started = False

    def observe(self, td: Any, y: Any, w: Any) -> Any:
        """Update the observer with (τ_d, τ_meas, ω_m) and return the attenuation γ."""
        if self.started:
            half = self.half
            tm = half * (y + self.y) - half * (td + self.td)
            hw = self.c_half_t * (w + self.w)
            de = tm * ((y - self.y) * self.c_inv_k - hw)
            dw = -(tm * hw)
            wl = half * (w + self.w) - (y - self.y) * self.c_inv_kt
        else:
            de = dw = self.zero
            wl = w
            self.started = True
        self.y, self.w, self.td = y, w, td
        self.energy = self.energy + de
        tank = self.tank + dw
        if tank > self.c_cap:
            tank = self.c_cap
        self.tank = tank
        g = self.zero
        if tank < self.zero:
            g = -tank * self.c_inv_tol
            if g > self.c_gmax:
                g = self.c_gmax
        self.attenuation = g
        self.omega_load = wl
        return g

    def values(self) -> list[Any]:
        """The real-valued state (for the finiteness check of the step)."""
        return [self.energy, self.tank, self.y, self.w, self.td]

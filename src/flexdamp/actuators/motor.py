"""Armature-controlled DC motor with back-emf and no inductance (Eq. 4.3)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["DCMotor", "armature_current"]


def armature_current(V, omega, K_B, R_a):
    """Armature current ``i = (V - K_B omega) / R_a`` (A) of motors at voltage ``V`` (V) and shaft
    speed ``omega`` (rad/s); arrays broadcast. The one place this law is written: plants, index
    forms and the integrators all come through here."""
    return (V - K_B * omega) / R_a


@dataclass(frozen=True)
class DCMotor:
    """Torque ``T_m = K_T / R_a (V - K_B omega)``, current ``i = (V - K_B omega) / R_a``.

    Parameters
    ----------
    K_T : float
        Torque constant (N m/A), > 0.
    K_B : float
        Back-emf constant (V s/rad), > 0.
    R_a : float
        Armature resistance (Ohm), > 0.
    rotor_inertia : float
        Rotor (plus screw or gear) inertia on the motor shaft (kg m^2), >= 0.
    V_max : float or None
        Voltage limit (V), > 0; ``None`` for no saturation.
    """

    K_T: float
    K_B: float
    R_a: float
    rotor_inertia: float = 0.0
    V_max: float | None = 100.0

    def __post_init__(self) -> None:
        for name in ("K_T", "K_B", "R_a"):
            value = getattr(self, name)
            if not (value > 0 and value < float("inf")):
                raise ValueError(f"motor.{name}: must be finite and > 0, got {value!r}")
        if not (self.rotor_inertia >= 0):
            raise ValueError(f"motor.rotor_inertia: must be >= 0 kg m^2, got {self.rotor_inertia!r}")
        if self.V_max is not None and not (self.V_max > 0):
            raise ValueError(f"motor.V_max: must be > 0 V or None, got {self.V_max!r}")

    @property
    def damping(self) -> float:
        """Back-emf damping on the shaft, ``K_T K_B / R_a`` (N m s/rad)."""
        return self.K_T * self.K_B / self.R_a

    @property
    def torque_per_volt(self) -> float:
        """Stall torque per volt, ``K_T / R_a`` (N m/V)."""
        return self.K_T / self.R_a

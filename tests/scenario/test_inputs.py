"""Bad input at the engine level: a ValueError with a one-line message naming the field."""

import math

import numpy as np
import pytest

from flexdamp.actuators import DCMotor, ProofMass, ReactionWheel, actuator_class
from flexdamp.control import lqr
from flexdamp.plant import assemble
from flexdamp.simulate import modal_initial_state, simulate
from flexdamp.structure import Beam

MOTOR = DCMotor(0.4237, 0.4237, 2.3)


def beam(n=4):
    return Beam(20.16, 1.339e7, 34.3, n)


def raises_naming(field, fn, *args, **kwargs):
    with pytest.raises(ValueError) as info:
        fn(*args, **kwargs)
    msg = str(info.value)
    assert field in msg, msg
    assert "\n" not in msg, msg
    return msg


@pytest.mark.parametrize("node", [0, 5, -1, 2.0, "2"])
@pytest.mark.parametrize("cls", [ProofMass, ReactionWheel])
def test_node_outside_the_beam(cls, node):
    raises_naming(f"{cls.kind}.node", assemble, beam(4), [cls(node, MOTOR)])


def test_two_actuators_of_a_kind_on_one_node():
    raises_naming("proof_mass.node", assemble, beam(4), [ProofMass(3, MOTOR), ProofMass(3, MOTOR)])


@pytest.mark.parametrize(
    "kwargs,field",
    [
        (dict(length=0.0), "length"),
        (dict(length=-3.0), "length"),
        (dict(length=math.nan), "length"),
        (dict(EI=0.0), "EI"),
        (dict(EI=-1.0), "EI"),
        (dict(EI=math.inf), "EI"),
        (dict(EI=(1e7, 1e7, -1e7, 1e7)), "EI"),
        (dict(EI=(1e7, 1e7)), "EI"),  # wrong number of per-element values
        (dict(mass_per_length=0.0), "mass_per_length"),
        (dict(mass_per_length=-34.3), "mass_per_length"),
        (dict(n_elements=0), "n_elements"),
        (dict(n_elements=-2), "n_elements"),
        (dict(n_elements=2.5), "n_elements"),
    ],
)
def test_bad_beam(kwargs, field):
    args = dict(length=20.16, EI=1.339e7, mass_per_length=34.3, n_elements=4) | kwargs
    raises_naming(field, Beam, **args)


@pytest.mark.parametrize("field", ["K_T", "K_B", "R_a"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_bad_motor_constant(field, value):
    args = dict(K_T=0.4237, K_B=0.4237, R_a=2.3) | {field: value}
    raises_naming(f"motor.{field}", DCMotor, **args)


def test_bad_motor_options():
    raises_naming("motor.rotor_inertia", DCMotor, 0.4237, 0.4237, 2.3, rotor_inertia=-1e-4)
    raises_naming("motor.V_max", DCMotor, 0.4237, 0.4237, 2.3, V_max=0.0)


@pytest.mark.parametrize(
    "cls,kwargs,field",
    [
        (ProofMass, dict(secondary_mass=0.0), "proof_mass.secondary_mass"),
        (ProofMass, dict(secondary_mass=-12.0), "proof_mass.secondary_mass"),
        (ProofMass, dict(stator_mass=-8.0), "proof_mass.stator_mass"),
        (ProofMass, dict(stator_inertia=-8.0), "proof_mass.stator_inertia"),
        (ProofMass, dict(secondary_inertia=math.nan), "proof_mass.secondary_inertia"),
        (ProofMass, dict(lead=0.0), "proof_mass.lead"),
        (ReactionWheel, dict(wheel_inertia=0.0), "reaction_wheel.wheel_inertia"),
        (ReactionWheel, dict(wheel_mass=-12.0), "reaction_wheel.wheel_mass"),
        (ReactionWheel, dict(stator_mass=-1.0), "reaction_wheel.stator_mass"),
        (ReactionWheel, dict(gear_ratio=-8e-4), "reaction_wheel.gear_ratio"),
    ],
)
def test_bad_actuator_parameters(cls, kwargs, field):
    raises_naming(field, cls, 2, MOTOR, **kwargs)


def test_unknown_actuator_name():
    msg = raises_naming("actuator", actuator_class, "foo")
    assert "foo" in msg and "proof_mass" in msg and "reaction_wheel" in msg
    assert actuator_class("proof_mass") is ProofMass
    assert actuator_class("reaction_wheel") is ReactionWheel


@pytest.mark.parametrize("modes", [0, 9, -1, "mode9", "mode0", "foo", "1,x", [], [1, 12]])
def test_bad_mode_number(modes):
    p = assemble(beam(4), [ProofMass(4, MOTOR)])
    raises_naming("initial", modal_initial_state, p, modes)


@pytest.mark.parametrize("energy", [0.0, -20.0, math.nan])
def test_bad_initial_energy(energy):
    p = assemble(beam(2), [])
    raises_naming("initial.energy", modal_initial_state, p, 1, energy=energy)


def test_bad_weight_shapes():
    p = assemble(beam(2), [ProofMass(2, MOTOR)])
    n, m = p.n_states, p.n_motors
    raises_naming("Q", lqr, p.A, p.B, Q=np.ones(n - 1))
    raises_naming("Q", lqr, p.A, p.B, Q=np.eye(n + 1))
    raises_naming("Q", lqr, p.A, p.B, Q=np.ones((n, n, 1)))
    raises_naming("Q", lqr, p.A, p.B, Q=np.full(n, np.nan))
    raises_naming("R", lqr, p.A, p.B, R=np.eye(m + 1))
    raises_naming("R", lqr, p.A, p.B, R=np.ones(m + 2))


def test_bad_simulation_arguments():
    p = assemble(beam(1), [ProofMass(1, MOTOR)])
    d = lqr(p.A, p.B)
    x0 = modal_initial_state(p, 1)
    raises_naming("x0", simulate, p, d, x0[:-1])
    raises_naming("t_max", simulate, p, d, x0, t_max=0.0)
    raises_naming("energy_tol", simulate, p, d, x0, energy_tol=1.5)
    raises_naming("out_dt", simulate, p, d, x0, out_dt=-0.01)
    raises_naming("options.cache_mb", simulate, p, d, x0, options={"cache_mb": 0.0})
    raises_naming("options.switch_step", simulate, p, d, x0, options={"switch_step": 0.0})
    raises_naming("options.step", simulate, p, d, x0, "rk2", {"step": 0.0})
    raises_naming("method", simulate, p, d, x0, "euler", t_max=0.01)
    raises_naming("V_max", simulate, p, d, x0, V_max=-5.0)

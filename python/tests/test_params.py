"""The controllers' keyword options are the parameters' one schema (tact_control::schema), as the CLI's
``--params`` file and a scenario file's ``[controller]`` table give it: flat keywords, nested tables
and a TOML file read by tomllib build the same controller (the same ``params``, the same torques),
and ``params`` is the struct serialised, which given back as keywords builds it again."""

import math
import tomllib

import numpy as np
import pytest

import tact
from test_control import inputs, step_all

# One parameter set in every part of the tree, as tests/param_schema.rs gives it to the Rust front ends.
PARAMS_TOML = """
virtual_mass = 2.5
max_repulsion = 20.0
never_seen = "no-user"
barrier = true
barrier_gains = [90.0, 18.0]

[monitor.risk]
sigma_gaze = 0.8

[protective]
retreat_speed = 0.2

[qp]
resolution = "weighted"
"""

FLAT = dict(
    virtual_mass=2.5,
    max_repulsion=20.0,
    never_seen="no-user",
    barrier=True,
    barrier_gains=(90, 18),
    sigma_gaze=0.8,
    protective={"retreat_speed": 0.2},
    resolution="weighted",
)


def test_flat_keywords_nested_tables_and_a_toml_file_are_one_controller(wam, tray):
    common = dict(tool_point=tray.tool_point, control_period=tray.timestep, solver_time_limit=math.inf)
    from_file = tact.Prioritized(wam, tray.skill, **tomllib.loads(PARAMS_TOML), **common)
    flat = tact.Prioritized(wam, tray.skill, **FLAT, **common)
    params = from_file.params
    assert params == flat.params
    assert params["virtual_mass"] == 2.5 and params["barrier"] is True
    assert params["monitor"]["risk"]["max_force"] == 20.0 and params["monitor"]["risk"]["sigma_gaze"] == 0.8
    assert params["monitor"]["tracker"]["never_seen"] == "no-user"
    assert params["barrier_gains"] == [90.0, 18.0] and params["protective"]["retreat_speed"] == 0.2
    assert params["qp"]["resolution"] == "weighted"
    # The solver's time limit: none, written as tact-qp writes ∞.
    assert params["qp"]["solver"]["time_limit"] == "inf"
    data = inputs(wam, tray, steps=60)
    torques = step_all(from_file, *data)
    assert np.isfinite(torques).all()
    np.testing.assert_array_equal(torques, step_all(flat, *data))
    # The parameters reach the controller: the defaults' torques differ.
    assert not np.array_equal(torques, step_all(tact.Prioritized(wam, tray.skill, **common), *data))


@pytest.mark.parametrize("build", [tact.Superposition, tact.Prioritized])
def test_params_given_back_build_the_same_controller(wam, tray, build):
    ctrl = build(wam, tray.skill, tool_point=tray.tool_point, never_seen="no-user", sigma_gaze=0.7)
    again = build(wam, tray.skill, **ctrl.params)
    assert again.params == ctrl.params
    data = inputs(wam, tray, steps=30)
    np.testing.assert_array_equal(step_all(again, *data), step_all(ctrl, *data))
    # The defaults are the serialised struct too.
    assert build(wam, tray.skill, **tact.controller_defaults(wam)).params["virtual_mass"] == tact.WAM_SIZING["virtual_mass"]


def test_mode_b_options_are_refused_by_mode_a(wam, tray):
    for option in (dict(barrier_distance=0.2), dict(qp={"task_damping": 2.0}), dict(resolution="weighted")):
        with pytest.raises(TypeError, match="unexpected keyword argument .*; the options are: "):
            tact.Superposition(wam, tray.skill, **option)
    with pytest.raises(ValueError, match=r"barrier_gains \(barrier_gains\[1\]\): -1 is outside its range: expected a finite number >= 0"):
        tact.Prioritized(wam, tray.skill, barrier_gains=[90, -1])
    with pytest.raises(TypeError, match=r"qp \(qp.task_dampin\): unknown field; the fields of `qp` are: "):
        tact.Prioritized(wam, tray.skill, qp={"task_dampin": 2.0})


def test_the_barriers_further_rows_are_keywords_with_their_ranges(wam, tray):
    corners = [[0.15, 0.1, 0.015], [0.15, -0.1, 0.015], [-0.15, 0.1, 0.015], [-0.15, -0.1, 0.015]]
    ctrl = tact.Prioritized(wam, tray.skill, barrier=True, barrier_links=1, object_points_in_tool=corners)
    assert ctrl.params["barrier_links"] == 1
    assert ctrl.params["object_points_in_tool"] == corners
    assert tact.Prioritized(wam, tray.skill).params["barrier_links"] == 3
    with pytest.raises(ValueError, match=r"barrier_links.*: 13 is outside its range: expected a whole number from 0 to 12"):
        tact.Prioritized(wam, tray.skill, barrier_links=13)
    with pytest.raises(ValueError, match=r"object_points_in_tool.*: 5 is outside its range: expected a whole number from 0 to 4"):
        tact.Prioritized(wam, tray.skill, object_points_in_tool=corners + [[0.0, 0.0, 0.0]])

"""The monitor's divergence check reads the food's velocity from the plant's state."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from manipulation.execute import ExecutionConfig
from manipulation.monitor import AcquisitionMonitor
from manipulation.trial_setup import setup_trial, station_for


def _monitor_on_a_falling_piece(food: str):
    """A monitor and a simulator of ``food`` dropped 3 cm onto the plate with a spin."""
    station = station_for(setup_trial("isolated", food, 2))
    context = station.create_context(render=False)
    pc = station.plant.GetMyMutableContextFromRoot(context)
    X_WO = station.food_body.EvalPoseInWorld(pc)
    p_WO = X_WO.translation() + [0.0, 0.0, 0.03]
    station.plant.SetFreeBodyPose(pc, station.food_body, RigidTransform(X_WO.rotation(), p_WO))
    v = station.plant.GetVelocities(pc)
    start = station.food_body.floating_velocities_start_in_v()
    v[start : start + 6] = [3.0, -2.0, 1.0, 0.2, -0.1, 0.3]  # w_WO, v_WO
    station.plant.SetVelocities(pc, v)
    monitor = AcquisitionMonitor(station, ExecutionConfig().criteria(), 10.0, 0.005)
    return station, monitor, context, pc


@pytest.mark.parametrize("food", ["apple", "grape", "spinach"])
def test_the_state_slice_is_the_food_velocity_in_the_world(food):
    """The slice the check reads is bit for bit the translational velocity Drake computes
    for the food's body, through a fall, a bounce and a spin."""
    station, monitor, context, pc = _monitor_on_a_falling_piece(food)
    simulator = Simulator(station.diagram, context)
    for k in range(1, 61):
        simulator.AdvanceTo(k * 0.005)
        from_state = station.plant.GetPositionsAndVelocities(pc)[monitor._v_WO]
        computed = station.food_body.EvalSpatialVelocityInWorld(pc).translational()
        assert np.array_equal(from_state, computed), k
        assert not monitor.check_divergence(pc)


def test_too_fast_or_not_finite_is_diverged():
    station, monitor, context, pc = _monitor_on_a_falling_piece("apple")
    plant, start = station.plant, station.food_body.floating_velocities_start_in_v()
    assert not monitor.check_divergence(pc)
    v = plant.GetVelocities(pc)
    v[start + 3 : start + 6] = [3.0, 3.0, 3.0]  # 5.2 m/s > the 5 m/s limit
    plant.SetVelocities(pc, v)
    assert monitor.check_divergence(pc)
    for bad in (math.nan, math.inf, 1e308):  # 1e308 twice overflows the state's sum
        station, monitor, context, pc = _monitor_on_a_falling_piece("apple")
        x = station.plant.GetPositionsAndVelocities(pc)
        assert pc.get_discrete_state(0).size() == x.size  # the plant's state [q; v]
        x[0] = bad
        x[1] = bad if bad == 1e308 else x[1]
        pc.SetDiscreteState(0, x)  # Drake's own setters refuse a state that is not finite
        assert monitor.check_divergence(pc) == (not math.isfinite(bad)), bad

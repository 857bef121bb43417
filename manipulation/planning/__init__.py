"""Motion planning for the bite-acquisition primitives: IK path, TOPP-RA, Ruckig, Plan.

``plan_primitive(station, primitive, X_WO_est)`` plans a primitive on a station from the
perceived food pose; :func:`plan_or_failure` turns a :class:`PlanningError` into a value
instead of an exception. A whole trial's plan (station, perceived pose and plan from the
seed) is :func:`manipulation.trial_setup.plan_trial`.
"""

from __future__ import annotations

from manipulation.planning.config import ArmLimits, PlanningConfig
from manipulation.planning.errors import PlanningError
from manipulation.planning.plan import Plan, plan_primitive, stroke_deviation

__all__ = [
    "ArmLimits",
    "Plan",
    "PlanningConfig",
    "PlanningError",
    "plan_or_failure",
    "plan_primitive",
    "stroke_deviation",
]


def plan_or_failure(station, primitive, X_WO_est, config: PlanningConfig | None = None):
    """(plan, None) or (None, PlanningError)."""
    config = PlanningConfig() if config is None else config
    try:
        return plan_primitive(station, primitive, X_WO_est, config=config), None
    except PlanningError as err:
        return None, err

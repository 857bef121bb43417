"""The typed planning failure: which stage failed and which constraint it could not meet."""

from __future__ import annotations

from manipulation.errors import BitesimError

STAGES = ("geometry", "ik", "collision", "toppra", "ruckig", "limits")


class PlanningError(BitesimError):
    """A primitive could not be planned. ``stage`` is one of :data:`STAGES`.

    ``constraint`` names what could not be met (e.g. "reach", "joint continuity",
    "clearance fork::head-plate::rim_3"), ``detail`` gives the numbers. A trial records
    it as a planning failure (:meth:`as_record`), never as a crash.
    """

    def __init__(self, stage: str, constraint: str, detail: str = ""):
        if stage not in STAGES:
            raise ValueError(f"unknown planning stage {stage!r}")
        self.stage = stage
        self.constraint = constraint
        self.detail = detail
        text = f"planning failed at stage {stage!r}: {constraint}"
        super().__init__(text + (f" ({detail})" if detail else ""))

    def __reduce__(self):  # picklable across processes (see ConfigError.__reduce__)
        return (type(self), (self.stage, self.constraint, self.detail))

    def as_record(self) -> dict:
        return {
            "status": "planning_failure",
            "stage": self.stage,
            "constraint": self.constraint,
            "detail": self.detail,
        }

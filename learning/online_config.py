"""The online episode's configuration and plan: :class:`OnlineConfig` (everything an
episode's decisions depend on), the policy config of a method with the evaluation's defaults,
and the seeded plan of items, scenes and trial seeds (see :mod:`learning.online`)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from learning.bandit_data import PRETRAIN_SETTINGS
from learning.bandits import ExpDecayConfig, LinUCBConfig, QueryGapConfig, registry
from learning.scoring import METHODS
from learning.seeds import generator
from learning.workload import MAIN, MODELS, WorkloadConfig
from manipulation.errors import ConfigError
from manipulation.seeding import hashed_seed
from manipulation.user_input import check_names

EXPERTS = ("oracle", "human")


def _default_scenes() -> tuple[str, ...]:
    from manipulation.scene_spec import scene_names

    return tuple(scene_names())


MAX_STEPS = 100_000  # an episode's whole plan is made up front (~200 B a step)


@dataclass(frozen=True)
class OnlineConfig:
    """Everything an episode's decisions depend on (besides the context function and the
    data). ``policy`` is the method's config: LinUCBConfig, ExpDecayConfig(c) or
    QueryGapConfig(w)."""

    foods: tuple[str, ...]
    method: str = "LinUCB-QG"
    policy: LinUCBConfig | ExpDecayConfig | QueryGapConfig = field(
        default_factory=lambda: QueryGapConfig(w=DEFAULT_W, linucb=LinUCBConfig(DEFAULT_ALPHA))
    )
    w_task: float = 0.7
    workload: WorkloadConfig = MAIN
    scenes: tuple[str, ...] = field(default_factory=_default_scenes)
    items: int = 4
    attempts: int = 3
    seed: int = 0
    expert: str = "oracle"
    pretrain: str = "TA_or_TV"

    def __post_init__(self) -> None:
        from manipulation.foods import food_names
        from manipulation.scene_spec import scene_names

        object.__setattr__(self, "foods", tuple(self.foods))
        object.__setattr__(self, "scenes", tuple(self.scenes))
        if self.method not in METHODS:
            raise ConfigError("method", self.method, METHODS)
        kind = registry.kind_of(self.method).config_type
        if not isinstance(self.policy, kind):
            raise ConfigError("policy", self.policy, f"a {kind.__name__} for {self.method}")
        if not (isinstance(self.w_task, (int, float)) and 0.0 < self.w_task < 1.0):
            raise ConfigError("w_task", self.w_task, "a number in (0, 1)")
        if not isinstance(self.workload, WorkloadConfig):
            raise ConfigError("workload", self.workload, "a WorkloadConfig")
        check_names("foods", self.foods, food_names(), "foods")
        check_names("scenes", self.scenes, scene_names(), "scenes")
        for name in ("items", "attempts"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ConfigError(name, v, "an int >= 1")
        if self.items * self.attempts > MAX_STEPS:  # the plan is made up front
            raise ConfigError(
                "items x attempts", self.items * self.attempts, f"at most {MAX_STEPS} steps"
            )
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ConfigError("seed", self.seed, "an int >= 0")
        if self.expert not in EXPERTS:
            raise ConfigError("expert", self.expert, EXPERTS)
        if self.pretrain not in PRETRAIN_SETTINGS:
            raise ConfigError("pretrain", self.pretrain, PRETRAIN_SETTINGS)

    @property
    def n_steps(self) -> int:
        return self.items * self.attempts

    @property
    def linucb(self) -> LinUCBConfig:
        return self.policy if isinstance(self.policy, LinUCBConfig) else self.policy.linucb

    def to_dict(self) -> dict:
        """Plain JSON data (``from_dict`` inverts it)."""
        d = asdict(self)
        d["foods"], d["scenes"] = list(self.foods), list(self.scenes)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> OnlineConfig:
        d = dict(d)
        d["policy"] = registry.config_from_dict(d["method"], d["policy"])
        d["workload"] = WorkloadConfig(**d["workload"])
        return cls(**d)

    def describe(self) -> str:
        lin = self.linucb
        kind = registry.kind_of(self.method)
        param = f" {kind.label(getattr(self.policy, kind.param))}" if kind.param else ""
        return (
            f"{self.method}{param} (alpha={lin.alpha:g}, lambda={lin.lam:g}), w_task="
            f"{self.w_task:g}, workload {self.workload.name}, {self.items} items x "
            f"{self.attempts} attempts, seed {self.seed}, expert {self.expert}, pretraining "
            f"{self.pretrain}"
        )


# The evaluation's choice on the shipped dataset under the default reading
# (docs/paper_comparison.md; tests/test_paper.py checks them against docs/paper/):
# the tuned alpha, and LinUCB-QG's best w and Exp-Decay's best c at w_task 0.7, main
# workload, M_wt.
DEFAULT_ALPHA = 0.1
DEFAULT_W = 0.25
DEFAULT_C = 0.025
DEFAULT_PARAMS = {"Exp-Decay": DEFAULT_C, "LinUCB-QG": DEFAULT_W}


def policy_config(
    method: str, alpha: float = DEFAULT_ALPHA, lam: float = 0.1, param: float | None = None
):
    """The registered config of ``method`` (:mod:`learning.bandits.registry`); ``param``
    defaults to ``DEFAULT_PARAMS`` (c of Exp-Decay, w of LinUCB-QG); LinUCB takes none."""
    kind = registry.kind_of(method)
    if param is None and kind.param is not None:
        param = DEFAULT_PARAMS[method]
    return kind.config(LinUCBConfig(alpha=alpha, lam=lam), param)


def workload_model(name: str) -> WorkloadConfig:
    if name not in MODELS:
        raise ConfigError("workload", name, MODELS)
    return MODELS[name]


# --------------------------------------------------------------------- the plan
@dataclass(frozen=True)
class PlannedStep:
    t: int
    item: int
    attempt: int
    food: str
    scene: str
    seed: int


def step_seed(master: int, t: int) -> int:
    """Online step ``t``'s trial seed (manipulation.seeding.hashed_seed)."""
    return hashed_seed(f"bitesim-online/{master}/{t}")


def plan_online(config: OnlineConfig) -> list[PlannedStep]:
    """The items, their scenes and every step's trial seed (fixed by the master seed)."""
    rng = generator(config.seed, "online_plan")
    foods: list[str] = []
    while len(foods) < config.items:
        foods += [config.foods[i] for i in rng.permutation(len(config.foods))]
    scenes = [config.scenes[i] for i in rng.integers(len(config.scenes), size=config.items)]
    steps = []
    for i in range(config.items):
        for j in range(config.attempts):
            t = i * config.attempts + j
            steps.append(PlannedStep(t, i, j, foods[i], scenes[i], step_seed(config.seed, t)))
    return steps

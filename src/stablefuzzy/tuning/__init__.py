"""Certified tuning of the fuzzy laws (issue 26): a design space in which every point is a valid law
(:mod:`.space`), goals as numbers (:mod:`.objective`) and a seeded, resumable search that returns only a fully
certified design (:mod:`.tuner`). ``docs/tuning.md`` walks through it."""

from stablefuzzy.tuning.objective import SOFT_GOALS, HardGoals, candidate_law, member_goals, population, soft_goals
from stablefuzzy.tuning.space import TUNABLE_LAWS, Candidate, DesignSpace
from stablefuzzy.tuning.tuner import DEFAULT_WEIGHTS, Evaluation, TuningError, TuningResult, tune

__all__ = ["DEFAULT_WEIGHTS", "SOFT_GOALS", "TUNABLE_LAWS", "Candidate", "DesignSpace", "Evaluation", "HardGoals",
           "TuningError", "TuningResult", "candidate_law", "member_goals", "population", "soft_goals", "tune"]

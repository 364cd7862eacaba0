"""The actuator: two membranes on one sealed fluid, under voltage and punch."""

from hcde.actuator.actuator import Actuator
from hcde.actuator.pair import Pair, PairProblem

__all__ = ["Actuator", "Pair", "PairProblem"]

"""Learning the feedforward of a repeated motion: the Plant / Learner API,
repetitive control (seed 000) and iterative learning control (seed 002)."""

from repetita.learning.api import Learner, LearningHistory, Plant, Trial, run_learning

__all__ = ["Learner", "LearningHistory", "Plant", "Trial", "run_learning"]

"""Physics: signals over time (exact piecewise polynomials), ROSCoq's ``changesTo`` and friends
(spec §1.1), the unicycle/iCreate model with rigorous position enclosures, and the train."""

from roscert.physics._actuator import VelocityActuator, polar_components
from roscert.physics._predicates import (
    between,
    changes_to,
    changes_to_witness,
    in_between_r,
    nbd_around,
    no_sign_change_during,
    non_neg_during,
    non_pos_during,
)
from roscert.physics._signal import PiecewisePolynomial, arb_of, breakpoints_between
from roscert.physics._streamed import RateLimitedActuator, approach
from roscert.physics._train import Train, TrainModel, check_train_physics
from roscert.physics._unicycle import (
    ICreate,
    PlanarPath,
    PolynomialPath,
    UnicycleModel,
    UnicyclePath,
    check_icreate_physics,
    unicycle_increment,
)

__all__ = [
    "ICreate",
    "PiecewisePolynomial",
    "PlanarPath",
    "PolynomialPath",
    "RateLimitedActuator",
    "Train",
    "TrainModel",
    "UnicycleModel",
    "UnicyclePath",
    "VelocityActuator",
    "approach",
    "arb_of",
    "between",
    "breakpoints_between",
    "changes_to",
    "changes_to_witness",
    "check_icreate_physics",
    "check_train_physics",
    "in_between_r",
    "nbd_around",
    "polar_components",
    "no_sign_change_during",
    "non_neg_during",
    "non_pos_during",
    "unicycle_increment",
]

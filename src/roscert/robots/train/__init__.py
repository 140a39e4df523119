"""The ROSCoq train example (spec §3), certified: ``TrainParams``, the CPS (``train_cps``), the
device specs ``ProximitySensor`` and ``SlowMotorQ``, the controller ``controller_program``."""

from roscert.robots.train._certify import (
    TrainCertificate,
    certify,
    find_counterexample,
    shrink_counterexample,
    write_counterexample_pictures,
)
from roscert.robots.train._params import (
    CONTROLLER_TIMINGS,
    MOTOR_POLICIES,
    TrainParams,
    load_params,
    params_from_mapping,
)
from roscert.robots.train._runs import STRATEGIES, RunError, TrainRun, campaign, simulate_run
from roscert.robots.train._specs import (
    BASEMOTOR,
    LEFT,
    MOTOR,
    PSENSOR,
    RIGHT,
    SWCONTROLLER,
    ProximitySensor,
    SlowMotorQ,
    controller,
    controller_program,
    proxsensor,
    sensor_view,
    train_cps,
)

__all__ = [
    "BASEMOTOR",
    "CONTROLLER_TIMINGS",
    "LEFT",
    "MOTOR",
    "MOTOR_POLICIES",
    "PSENSOR",
    "RIGHT",
    "STRATEGIES",
    "RunError",
    "TrainCertificate",
    "TrainRun",
    "campaign",
    "certify",
    "find_counterexample",
    "shrink_counterexample",
    "simulate_run",
    "write_counterexample_pictures",
    "SWCONTROLLER",
    "ProximitySensor",
    "SlowMotorQ",
    "TrainParams",
    "controller",
    "controller_program",
    "load_params",
    "params_from_mapping",
    "proxsensor",
    "sensor_view",
    "train_cps",
]

"""The ROSCoq train example (spec §3), certified: ``TrainParams``, the CPS (``train_cps``), the
device specs ``ProximitySensor`` and ``SlowMotorQ``, the controller ``controller_program``."""

from roscert.robots.train._certify import (
    SCHEMA,
    TrainCertificate,
    certify,
    params_sha256,
    program_sha256,
    property_text,
    write_counterexample_pictures,
)
from roscert.robots.train._params import (
    CONTROLLER_TIMINGS,
    TrainParams,
    load_params,
    params_from_mapping,
)
from roscert.robots.train._paramsfile import params_toml
from roscert.robots.train._program import MOTOR, PSENSOR, controller_program
from roscert.robots.train._runs import (
    LATE,
    STRATEGIES,
    Counterexample,
    SearchCampaign,
    TrainRun,
    adversarial_search,
    campaign,
    find_counterexample,
    run_horizon,
    simulate_run,
)
from roscert.robots.train._specs import (
    BASEMOTOR,
    LEFT,
    RIGHT,
    SWCONTROLLER,
    ProximitySensor,
    SlowMotorQ,
    controller,
    proxsensor,
    sensor_view,
    train_cps,
)
from roscert.verify import MOTOR_POLICIES

__all__ = [
    "SCHEMA",
    "params_sha256",
    "program_sha256",
    "property_text",
    "BASEMOTOR",
    "CONTROLLER_TIMINGS",
    "LEFT",
    "MOTOR_POLICIES",
    "MOTOR",
    "PSENSOR",
    "RIGHT",
    "STRATEGIES",
    "Counterexample",
    "LATE",
    "SearchCampaign",
    "TrainCertificate",
    "TrainRun",
    "campaign",
    "certify",
    "find_counterexample",
    "adversarial_search",
    "run_horizon",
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
    "params_toml",
    "proxsensor",
    "sensor_view",
    "train_cps",
]

"""The iRobot Create go-to-point example (ROSCoq ``icreateMoveToLoc``, spec §2), built only from
roscert's public API.

* Parameters and assumptions: :class:`ICreateParams` (``DEFAULT_PARAMS``), ``motorPrec`` models
  :class:`AffineMotorPrec`, :class:`TableMotorPrec`.
* Program: :func:`robot_pure_program` (``robotPureProgam``, generic over the number type),
  topics :data:`VELOCITY`, :data:`TARGETPOS`, the controller :func:`controller` (pure) and
  :func:`doubling_controller` (the stateful variant of ``icreateConcrete.v``).
* Specs and CPS: :func:`hw_agent` (``HwAgent``), :func:`external_agent`, :func:`network_model`,
  :func:`icreate_cps` (locations ``MOVABLEBASE``, ``SWNODE``, ``EXTERNALCMD``), and
  :func:`ros_example` for ``roscert run icreate``.
* The paper's bounds: :func:`paper_bounds` → :class:`PaperBounds` / :class:`PaperBox`.
* Certificates: :func:`certify_target` → :class:`ICreateCertificate` (proved boxes at ``mt3`` and
  at rest, witness, paper box, JSON); :func:`schedule_for` (the kernel's input for a target).
* :func:`adversarial_spread` — a float adversarial search inside the same envelopes (a *tested*
  claim, used to measure tightness).
* Campaigns: :func:`run_campaign` → :class:`ICreateCampaign` (exact simulator runs checked by
  ``CPS.check`` or a vectorised float campaign, against a certificate's boxes: spread, escapes,
  tightness), :func:`exact_runs`, :func:`write_certificate_report` (the HTML page with the plot),
  :func:`attack_and_report` (that page with a small adversarial campaign).
* The paper's experiment (spec §5): :func:`paper_experiment` → :class:`ExperimentRow`,
  :func:`experiment_results`, :func:`experiment_markdown`, :func:`write_experiments_doc`,
  :func:`generated_block` (``docs/experiments.md``).
* Checking a recorded run against a certificate (``roscert check-trace``, label **checked**):
  :func:`check_icreate_run`, :func:`load_certificate`, :func:`params_from_json`,
  :func:`sim_odometry` (odometry samples of a simulated run).
* Parameter files (TOML): :func:`load_params`, :func:`params_from_toml`, :func:`params_toml`.
"""

from roscert.robots.icreate._adversary import AdversaryResult, adversarial_spread
from roscert.robots.icreate._bounds import PaperBounds, PaperBox, paper_bounds
from roscert.robots.icreate._campaign import (
    ADVERSARIAL_CORNERS,
    FLOAT_ULPS_PER_STEP,
    ExactRun,
    ICreateCampaign,
    attack_and_report,
    exact_runs,
    float_tolerance,
    run_campaign,
    write_certificate_report,
)
from roscert.robots.icreate._certify import (
    EVENTS,
    ICreateCertificate,
    certify_target,
    params_json,
    params_sha256,
    program_sha256,
    sim_witness,
)
from roscert.robots.icreate._check_run import (
    TRACE_ONLY_CHECKS,
    check_icreate_run,
    check_icreate_topics,
    load_certificate,
    params_from_json,
    sim_odometry,
)
from roscert.robots.icreate._experiment import (
    MEASURED,
    PARAMETER_SETS,
    ExperimentRow,
    experiment_markdown,
    experiment_results,
    generated_block,
    paper_experiment,
    write_experiments_doc,
)
from roscert.robots.icreate._params import (
    DEFAULT_PARAMS,
    AffineMotorPrec,
    ICreateParams,
    MotorPrec,
    TableMotorPrec,
    default_motor_prec,
)
from roscert.robots.icreate._paramsfile import (
    load_params,
    params_from_mapping,
    params_from_toml,
    params_toml,
)
from roscert.robots.icreate._program import (
    TARGETPOS,
    VELOCITY,
    DoublingDelayHandler,
    GoToPoint,
    controller,
    controller_handler,
    doubling_controller,
    robot_pure_program,
)
from roscert.robots.icreate._region import ICreateRegionCertificate, certify_region
from roscert.robots.icreate._schedule import schedule_for
from roscert.robots.icreate._specs import (
    EXTERNALCMD,
    MOVABLEBASE,
    SWNODE,
    delivery_bounds,
    external_agent,
    hw_agent,
    hw_device,
    icreate_cps,
    network_model,
    ros_example,
)

__all__ = [
    "ADVERSARIAL_CORNERS",
    "DEFAULT_PARAMS",
    "EVENTS",
    "EXTERNALCMD",
    "FLOAT_ULPS_PER_STEP",
    "MEASURED",
    "PARAMETER_SETS",
    "MOVABLEBASE",
    "SWNODE",
    "TARGETPOS",
    "VELOCITY",
    "AdversaryResult",
    "AffineMotorPrec",
    "DoublingDelayHandler",
    "ExactRun",
    "ExperimentRow",
    "GoToPoint",
    "ICreateCampaign",
    "ICreateCertificate",
    "ICreateParams",
    "ICreateRegionCertificate",
    "MotorPrec",
    "PaperBounds",
    "PaperBox",
    "TableMotorPrec",
    "adversarial_spread",
    "attack_and_report",
    "certify_region",
    "certify_target",
    "TRACE_ONLY_CHECKS",
    "check_icreate_run",
    "check_icreate_topics",
    "controller",
    "controller_handler",
    "default_motor_prec",
    "delivery_bounds",
    "doubling_controller",
    "exact_runs",
    "experiment_markdown",
    "experiment_results",
    "external_agent",
    "float_tolerance",
    "generated_block",
    "hw_agent",
    "hw_device",
    "icreate_cps",
    "load_certificate",
    "load_params",
    "network_model",
    "paper_bounds",
    "paper_experiment",
    "params_from_json",
    "params_from_toml",
    "params_from_mapping",
    "params_json",
    "params_sha256",
    "params_toml",
    "program_sha256",
    "robot_pure_program",
    "ros_example",
    "run_campaign",
    "schedule_for",
    "sim_odometry",
    "sim_witness",
    "write_certificate_report",
    "write_experiments_doc",
]

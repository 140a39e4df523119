"""Verification: proved claims and the certificates built on them (design §2, §3, §3a).

* :class:`Proved` — a claim established for all behaviours its specs allow; only the kernel
  (``roscert.verify._kernel``, see ``docs/trusted-base.md``) can create one. Its ``label`` is
  ``"proved"`` once a passing :class:`Witness` execution is attached, ``"unknown"`` before;
  a witness is made only by :func:`checked_witness` (which runs ``CPS.check`` itself).
* :func:`prove_spec_conflict` — the only way to **vacuous**: every solver answers ``unsat`` to
  the spec constraints (:class:`SpecConflict`, naming the conflicting specs).
* The closed set of property rules (each a kernel result for the whole property):
  :func:`prove_coordinate_bound` (``StaysBelow``/``StaysAbove`` at every time →
  :class:`CoordinateBound`), :func:`prove_keep_apart` (:class:`KeepApartBound`),
  :func:`prove_within_radius` (rest within a radius of a point → :class:`WithinRadius`),
  :func:`prove_all` (:class:`AllClaims`), :func:`prove_region_cover` (the leaves tile the region,
  checked in the kernel; the bound is their maximum → :class:`RegionCover`, leaves
  :class:`LeafBox`); pose boxes at instants are :func:`prove_reach`'s claim itself.
* Unicycle reachability (the iCreate's, reusable for any robot with unicycle kinematics):
  :class:`VelocityCommand`, :class:`UnicycleSchedule`, :func:`prove_reach` → :class:`UnicycleReach`
  with :class:`PoseBox` per instant (``"rest"``, or the receipt of a command such as ``"mt3"``).
* Region certificates: :func:`prove_target_error` (a reach proof + a box of targets →
  :class:`TargetError`: distance and target-frame errors for every target of the box),
  :func:`branch_and_bound` over :class:`RegionBox` es with :class:`Outcome` s → :class:`Search`,
  :class:`BoxField` (balls with half-open sides, for programs that branch on a box's face).
* Building blocks: :func:`receive_intervals` (``SwSemantics`` + ``accDelDelay`` → when each output
  can arrive), :func:`changes_to_envelope` (the ``changesTo`` envelope of a command sequence).
* Over all time: :func:`prove_sweep` (a reach proof → :class:`SweptTube`, boxes covering every
  instant), :class:`Placement` (a robot's frame in the world), :func:`separation_bound` (proved
  lower bound on the distance between two robots, :class:`Separation`).
* CPS → kernel inputs: :func:`cps_schedules` (exact handler outputs and receive-time intervals
  through a whole CPS, one :class:`UnicycleSchedule` per actuator).
* SMT (kernel): :class:`SmtQuery` (SMT-LIB 2.6 text whose ``unsat`` is the claim), :func:`decide`
  / :func:`decide_all` (allow-listed :data:`ALLOWED_SOLVERS`, answers :class:`SmtAnswer` tagged
  with solver and version), :func:`prove_invariant` (the SMT rule: every obligation ``unsat`` →
  ``Proved[InvariantBound]``, :class:`SmtOutcome`).
* The train (spec §3): :class:`TrainSafetyModel` (with :class:`Delay` per stage,
  :data:`MotorPolicy`), :func:`worst_case_excursion` → :class:`Excursion` (exact supremum of
  ``|posX|``), :class:`TrainAutomaton` (the inductive invariant's obligations).
* Checking one concrete run (the **checked** label, not a proof): :func:`check_cps_run` →
  :class:`CheckResult` per assumption (``handlerOutput``, ``timingAcc``, ``SwSemantics``,
  ``accDelDelay``, ``EOReliableDelivery``, ``eventAxioms``) with :class:`Finding` s naming the
  events and the excess, gathered in a :class:`RunCheck`; :func:`q_decimal` prints rationals.
* Certificate formatting: :func:`q_str` (``"p/q"``), :func:`interval_json` (outward decimals);
  provenance fields of every certificate: :func:`binding` (the bound items: ``roscert_version``,
  ``program_sha256``, ``specs_sha256``, ``params_sha256`` with the module lists and ``params``;
  :class:`Bound`, the certificate classes' accessors of them;
  built from :func:`modules_sha256` / :func:`files_sha256`, :func:`module_label` and
  :func:`json_sha256`), :func:`source_sha256` (one module), :func:`library_versions`
  (``versions``), :func:`utc_now` (``created``).
"""

from roscert.verify._boxfield import BoxField
from roscert.verify._check_run import (
    CheckResult,
    Finding,
    RunCheck,
    check_cps_run,
    check_delivery_delays,
    check_delivery_structure,
    check_handler_outputs,
    check_run_axioms,
    check_send_timing,
    check_sw_structure,
    q_decimal,
)
from roscert.verify._closed_loop import closed_loop, periodic_sensors
from roscert.verify._cps_reach import Delivery, MessageFlow, cps_message_flow, cps_schedules
from roscert.verify._format import interval_json, q_str
from roscert.verify._kernel._proved import Claim, Proved, Witness, checked_witness
from roscert.verify._kernel._reach import (
    PoseBox,
    UnicycleReach,
    UnicycleSchedule,
    VelocityCommand,
    prove_reach,
)
from roscert.verify._kernel._rules import (
    AllClaims,
    CoordinateBound,
    KeepApartBound,
    LeafBox,
    RegionCover,
    WithinRadius,
    prove_all,
    prove_coordinate_bound,
    prove_keep_apart,
    prove_region_cover,
    prove_within_radius,
)
from roscert.verify._kernel._sampled import (
    ClosedLoopTube,
    SampledLoop,
    closed_loop_sweep,
    prove_closed_loop,
)
from roscert.verify._kernel._smt import (
    ALLOWED_SOLVERS,
    SmtAnswer,
    SmtQuery,
    SolverName,
    decide,
    decide_all,
    smt_real,
    solver_version,
)
from roscert.verify._kernel._smt_rule import InvariantBound, SmtOutcome, prove_invariant
from roscert.verify._kernel._sweep import (
    Placement,
    Separation,
    SweptPiece,
    SweptTube,
    prove_sweep,
    separation_bound,
)
from roscert.verify._kernel._target import TargetError, prove_target_error
from roscert.verify._kernel._timing import receive_intervals
from roscert.verify._kernel._tube import changes_to_envelope
from roscert.verify._kernel._vacuity import SpecConflict, prove_spec_conflict
from roscert.verify._provenance import (
    Bound,
    binding,
    files_sha256,
    is_roscert_module_name,
    json_sha256,
    library_versions,
    module_label,
    modules_sha256,
    source_sha256,
    utc_now,
)
from roscert.verify._region import Mapper, Outcome, RegionBox, Search, branch_and_bound
from roscert.verify._train_invariant import TrainAutomaton
from roscert.verify._train_reach import (
    MOTOR_POLICIES,
    Delay,
    Excursion,
    MotorPolicy,
    TrainSafetyModel,
    worst_case_excursion,
)

__all__ = [
    "ClosedLoopTube",
    "SampledLoop",
    "closed_loop",
    "periodic_sensors",
    "closed_loop_sweep",
    "prove_closed_loop",
    "Bound",
    "binding",
    "files_sha256",
    "is_roscert_module_name",
    "module_label",
    "modules_sha256",
    "json_sha256",
    "library_versions",
    "source_sha256",
    "utc_now",
    "ALLOWED_SOLVERS",
    "MOTOR_POLICIES",
    "Delay",
    "Excursion",
    "InvariantBound",
    "MotorPolicy",
    "SmtAnswer",
    "SmtOutcome",
    "SmtQuery",
    "SolverName",
    "TrainAutomaton",
    "TrainSafetyModel",
    "decide",
    "decide_all",
    "prove_invariant",
    "smt_real",
    "solver_version",
    "worst_case_excursion",
    "CheckResult",
    "Finding",
    "RunCheck",
    "check_cps_run",
    "check_delivery_delays",
    "check_delivery_structure",
    "check_handler_outputs",
    "check_run_axioms",
    "check_send_timing",
    "check_sw_structure",
    "q_decimal",
    "BoxField",
    "Mapper",
    "Outcome",
    "RegionBox",
    "Search",
    "TargetError",
    "branch_and_bound",
    "prove_target_error",
    "Claim",
    "Delivery",
    "MessageFlow",
    "cps_message_flow",
    "cps_schedules",
    "Placement",
    "Separation",
    "SpecConflict",
    "SweptPiece",
    "SweptTube",
    "prove_sweep",
    "prove_spec_conflict",
    "separation_bound",
    "PoseBox",
    "Proved",
    "UnicycleReach",
    "UnicycleSchedule",
    "VelocityCommand",
    "Witness",
    "checked_witness",
    "AllClaims",
    "CoordinateBound",
    "KeepApartBound",
    "LeafBox",
    "RegionCover",
    "prove_all",
    "prove_coordinate_bound",
    "prove_keep_apart",
    "prove_region_cover",
    "WithinRadius",
    "prove_within_radius",
    "changes_to_envelope",
    "interval_json",
    "prove_reach",
    "q_str",
    "receive_intervals",
]

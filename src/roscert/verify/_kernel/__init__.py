"""The trusted kernel of ``roscert.verify`` (design §2, §6; listed in ``docs/trusted-base.md``).

Only the modules of this package can create a :class:`~roscert.verify.Proved` result. Keep it
small: ``_proved.py`` (the token, ``Proved``, ``Witness``), ``_balls.py`` (ball conversions, sin/cos
ranges), ``_timing.py`` (receive-time intervals from ``SwSemantics`` and ``accDelDelay``),
``_tube.py`` (``changesTo`` envelopes of a command sequence), ``_reach.py`` (unicycle
reachability), ``_target.py`` (the error relative to a box of targets), ``_smt.py`` (the
allow-listed SMT deciders), ``_smt_rule.py`` (every obligation ``unsat`` → a proved invariant
bound), ``_rules.py`` (property rules, region cover), ``_vacuity.py`` (spec constraints ``unsat``
for every solver → the specs admit no run: the only **vacuous**).

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

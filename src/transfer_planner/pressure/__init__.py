"""Contact pressure under a padded robot forearm sinking into soft tissue over bone.

* :mod:`.model` — the fast smooth model the planner and forces use: ``ContactParams``,
  ``contact_pressure(N, L, params)`` (numpy batches or CasADi), ``casadi_function``, statuses for
  wrap-around / bottoming-out / the FE reference's surface instability / outside the fit,
  ``limit_force_N``;
* :mod:`.band` — nominal + low/high band over the tissue and pad parameters of a body region
  (``region_band``, ``pressure_band``), kPa and mmHg, context values;
* :mod:`.plotting` — ``plot_pressure_profile``: pressure across the contact with the outline;
* :mod:`.hertz` — Hertz line contact (named comparison only; out of its assumptions here);
* :mod:`.fe` — finite-element reference (scikit-fem): plane strain, nearly incompressible
  neo-Hookean layer bonded to bone, exact circular padded forearm, frictionless unilateral contact;
* :mod:`.cases`, :mod:`.fit` — offline FE case generator and fit (``transfer-planner pressure-fe``);
* :mod:`.tissue` — tissue and pad parameters per region with sources (``data/tissue/``).
"""

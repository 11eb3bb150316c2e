"""The thesis reproduced: every figure of Chapters 4-6 beside its caption,
every claim of Sections 6.2-6.6 and 7.1-7.2 with its number, rule and
verdict, and the thesis-controller campaign table (``drake-quad
reproduce``). The top floor below the CLI: it composes the experiments,
planning, vision, the mission and the campaigns, and nothing imports it
but the CLI.

A verdict is a rule applied to typed values, never a reading of a message:

- :mod:`~drake_quad.reproduce.rules`: the thesis phrase (quote, section,
  page, line), the bounds, the verdict; :mod:`~drake_quad.reproduce.claim`:
  a claim row (its verdict is its rule on its values) and the rule book;
  :mod:`~drake_quad.reproduce.solver_outcome`: solver statuses as one
  typed outcome; :mod:`~drake_quad.reproduce.closed_forms`: the closed
  forms the rules use (derived in docs/closed_forms.md).
- The claims: ``claims_tracking`` (6.2-6.4.2, 6.4.4), ``claims_payload``
  (6.3.3, 6.4.2, 6.6.1), ``claims_landing`` (6.4.3, flown as written and as
  the thesis describes it), ``claims_comparisons`` (6.5-6.6, 4.6),
  ``claims_system`` (7.1); :mod:`~drake_quad.reproduce.claims` lists them
  all and the sentences read without a measurable claim.
- The figures: ``chapter6`` and ``landing_figures`` (the closed-loop
  figures, drawn from the runs their claims judge, :mod:`runs`),
  ``trajopt_figures``, ``vision_figures``, ``figures`` (Chapters 4/5,
  diagrams), ``illustrations`` (Figs 4.2, 4.5, 5.13), ``render_figures``
  and ``scene_views`` (the rendered scenes, checked in their label image),
  ``mission_views``; :mod:`~drake_quad.reproduce.figure_catalog`: the 107
  figures, their captions and where the thesis prints them.
- The report: :mod:`~drake_quad.reproduce.report` (report.md, report.html,
  claims.json), :mod:`~drake_quad.reproduce.sections`,
  :mod:`~drake_quad.reproduce.deviations`; the trial:
  :mod:`~drake_quad.reproduce.trial`, :mod:`~drake_quad.reproduce.trial_store`
  (the committed campaign results).
"""

"""The simulated soccer field (pymunk) and everything specific to it.

Physics (:mod:`~runtime.field.physics`), sensing (:mod:`~runtime.field.sensing`),
estimation, navigation, the thesis' primitives (:mod:`~runtime.field.primitives`) and
heuristics, scenario files (:mod:`~runtime.field.scenario`), the
:class:`~runtime.field.fieldworld.FieldWorld` the engine drives, and running a scenario
(:func:`runtime.field.run.run_scenario`). The generic engine in :mod:`runtime` knows
none of it. Import from the submodules; this package re-exports nothing.
"""

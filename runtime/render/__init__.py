"""Pictures of a finished run (never drawn inside the simulation loop).

:func:`runtime.render.plot.plot_png` draws the field like thesis Figs 8.1-8.3;
:func:`runtime.render.replay.replay_html` writes a self-contained HTML replay.
"""

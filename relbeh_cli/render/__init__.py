"""Pictures of a finished run (never drawn inside the simulation loop).

:func:`relbeh_cli.render.plot.plot_png` draws the field like thesis Figs 8.1-8.3;
:func:`relbeh_cli.render.html.replay_html` writes a self-contained HTML replay.
"""

"""Figures, animations and the report page, all drawn from recorded episodes (never from a live env).

matplotlib is only imported inside these modules, and they draw on plain
``matplotlib.figure.Figure`` objects rendered by Agg: no pyplot state, no GUI
backend, so they work on headless machines and inside tests. Nothing in the
core package imports this package.

Modules: :mod:`.trajectories` (paper Fig. 5), :mod:`.scenario` (Figs. 1 and 3),
:mod:`.animation` (GIF/MP4), :mod:`.curves` (Fig. 4), :mod:`.report` (HTML + Markdown).
"""

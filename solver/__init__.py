"""Sit-to-stand optimal control: the paper's six-link planar model with a flexible trunk, solved by DMOC.

Pure numerics: nothing here knows of HTTP, Redis or Plotly. `solver.scenario` imports without CasADi.
"""

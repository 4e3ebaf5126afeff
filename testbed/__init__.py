"""The testbed: the ``becca`` command line and the benchmark suite.

This package joins the agent (:mod:`becca`) and the worlds (:mod:`worlds`); neither
of those imports it. :mod:`testbed.cli` is the command line, :mod:`testbed.bench`
runs worlds x agents x seeds in parallel and reports on them. The OpenGL backend of
MuJoCo worlds is chosen by :func:`worlds.render.ensure_backend`, in each process.
"""

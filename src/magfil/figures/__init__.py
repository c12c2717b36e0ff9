"""Figures, movies and the one-command reproduction of the seed paper.

Modules (imported on demand, so that ``import magfil`` never loads matplotlib):

* :mod:`magfil.figures.style` - markers, colours and fonts of the paper's figures;
* :mod:`magfil.figures.paper` - one function per figure (data in, ``Figure`` out);
* :mod:`magfil.figures.movies` - the ESI animations;
* :mod:`magfil.figures.reproduce` - :func:`~magfil.figures.reproduce.reproduce`, which runs
  every computation, draws every figure and writes ``REPRODUCTION.md``.
"""

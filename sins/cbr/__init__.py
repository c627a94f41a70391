"""Continuous case-based reasoning (paper 4).

Public names:

* ``retrieve``, ``similarity_matrix`` (``retrieve``) — the exhaustive sliding-window
  match as a pure array kernel;
* ``Perceiver``, ``History``, ``INPUT_NAMES`` (``perception``) — associations and the
  environment history;
* ``update_stats``, ``outcome``, ``reinforce``, ``explore``, ``choose_values`` … (``learning``)
  — the learning rules;
* ``CaseLibrary``, ``LibraryShape``, ``save_library``, ``load_library`` (``library``) — cases
  and the versioned ``.npz`` format;
* ``SinsTuner`` (``tuner``) — Algorithm 1 as a tuner of the reactive navigator.
"""

from sins.cbr.retrieve import retrieve, similarity_matrix

__all__ = ["retrieve", "similarity_matrix"]

"""The commands of the ``hpso`` command line (:mod:`hpso_cpp.cli` parses the arguments): each
calls the package's functions and prints their results. ``field``, ``score`` and ``plan`` are
in :mod:`.maps`, ``table5`` and ``validate`` in :mod:`.runs`, what they share in :mod:`.common`."""

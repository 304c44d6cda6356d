"""The compiled engine: kernels generated from a law of ``system.laws``, named after the
``kernel`` and ``method`` names users pass.

* ``lanes`` - RK4 for ensembles of small rings, members innermost (SIMD across members).
* ``member`` - RK4 one member at a time per thread, SIMD across agents; the ring's field.
* ``blocks`` - RK4 on a ring's tiles of blocks that the threads share, several steps at once.
* ``dopri5`` - Dormand-Prince 5(4) with per-member step control.
* ``general`` - RK4 and Dormand-Prince for any pursuit graph, moving and several beacons
  (the run's ``kernel`` is "general"); the others are the paper's configuration's.
* ``arith`` - the RK4 step's arithmetic beside the field (turns, swept distances, counts).
* ``drivers`` - the choice of kernel, argument checks and the threads.
* ``generate`` - :func:`~.generate.kernels`: the drivers with a law bound to every kernel.
"""

"""One thread for small parallel loops.

Numba's parallel loops (its OpenMP threading layer) wake the pool's other threads at the start of every
loop. With the passive wait policy that ``import hvisph`` sets (a spinning pool steals the cores of a
busy machine: two 2-thread runs on 2 cores ran 4 times slower with spinning threads,
docs/benchmarks.md, "... and threads for small loops") the wake-up costs about 60 us on the 2-core machines of
docs/benchmarks.md, against about 3 us to switch the calling thread's thread count
(``numba.set_num_threads`` is thread-local). With two threads a loop of serial time W then takes
W/2 + 60 us, so one thread is the faster below W = 120 us: below some 4,000 items of a light loop
(a few tens of ns an item: the kicks, the EOS, the source gather; :data:`LIGHT_SERIAL_BELOW`) and below
about 128 elements of the FE element update (about 1 us an element; :data:`ELEMENT_SERIAL_BELOW`).
:func:`call` runs a kernel on the calling thread alone when its loop is shorter than that; the results
do not depend on the thread count (tests/test_thread_count.py).
"""

from __future__ import annotations

import numba

#: light loops (a few tens of ns an item) of fewer items run on one thread
LIGHT_SERIAL_BELOW = 4096
#: FE element loops (about 1 us an element) of fewer elements run on one thread
ELEMENT_SERIAL_BELOW = 128


def call(kernel, n_items: int, serial_below: int, *args):
    """``kernel(*args)``, on the calling thread alone when ``n_items`` < ``serial_below``."""
    if n_items >= serial_below:
        return kernel(*args)
    threads = numba.get_num_threads()
    if threads == 1:
        return kernel(*args)
    numba.set_num_threads(1)
    try:
        return kernel(*args)
    finally:
        numba.set_num_threads(threads)

"""Generic helpers every stage may use, importing nothing else of sunsim: errors, units,
seeded random components (:mod:`~.rng`), spectra, the package version.

The bottom of the stage order (see ``tests/test_layout.py``): ``core`` → ``config`` → ``optics``
→ ``scene`` → ``events`` → ``io`` → ``pipeline`` → ``benchmarks`` → ``analysis`` →
``validation`` → ``experiments`` → ``cli``.
"""

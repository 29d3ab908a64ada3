"""The hostile-input corpus: every bad (and borderline good) request, generated from a table.

``cases.CASES`` is the table; ``build`` writes the bytes. ``python -m corpus.cases DIR``
(from ``tests/``) writes each case's body to ``DIR`` for use with curl.
"""

HOST = "127.0.0.1:8000"  # the Host header of every case that sends none of its own: a local server's

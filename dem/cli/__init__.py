"""Layer 9 — the command line ``python -m dem``: one module per subcommand, each exposing
``register(subparsers)``.  Parsing, human/JSON output and exit codes only; the science is in
the layers below.

May import: every layer.
"""

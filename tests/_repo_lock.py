"""A lock between test processes (pytest-xdist workers) around the one test that edits a file of
the repository for a moment (tests/test_workflow.py: a module of the packing rule, to show that
editing it reruns the rule) and the tests that assert which jobs a workflow run reruns
(tests/test_mix_workflow.py).  A workflow that runs in another worker during that edit sees the
module newer than its outputs and reruns rules that import it: seen once in a CI run as a
checkpoint rerun in the mix test's dry run.  The editor holds it exclusively; the others shared."""
from __future__ import annotations

import contextlib
import fcntl
import tempfile
from pathlib import Path

LOCK_FILE = Path(tempfile.gettempdir()) / "concrete-dem-tests-repo-code.lock"


@contextlib.contextmanager
def repo_code_lock(exclusive: bool = False):
    """Hold the lock (exclusive: while editing a repository file; shared: while running a
    workflow whose rerun set a test asserts)."""
    with open(LOCK_FILE, "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)

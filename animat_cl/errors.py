"""The exception types of errors a user can cause.

``animat-cl`` turns a ``UserError`` into one line on stderr and exit code 2;
any other exception is a bug and keeps its traceback.  Every user-facing
error type derives from it: ``config.ConfigError``, ``RunFileError`` (here,
since both ``runfile`` and ``filesafe`` raise it; ``runfile.RunFileError`` is
the same class), ``evaluator.DeviceError``, ``sweep.SpecError``.  It is a
``ValueError`` so that callers of the Python API that catch ``ValueError``
keep working.
"""

from __future__ import annotations


class UserError(ValueError):
    """Bad input or a bad file: the message is one line that names what to fix."""


class RunFileError(UserError):
    """A run file that is missing, truncated, corrupt, damaged, read-only, in use or not an animat-cl run."""
